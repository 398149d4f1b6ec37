# @package _global_
# Table 6.1's runs: practice + fRVM-RL exactly as fig-6.4's arm (conf/arm/fig_6_4/frvm.yaml:
# 100 dynamics samples, state-change targets, gamma_k = 20, at most 100 iterations; fRVM-RL
# gamma_k = 20, c = 0.2, at most 10 iterations), one run per seed.
defaults:
  - /arm/fig_6_4@_global_: frvm
arm: frvm
