# @package _global_
# RVM-RL (Algorithm 2) as fig-4.3's arm (conf/arm/fig_4_3/rvm.yaml: gamma_k = 0.1, c = 1.0, at
# most 100 iterations, tolerance 1e-5, tau 1.5), with this figure's discount and schedule.
defaults:
  - /arm/fig_4_3@_global_: rvm
arm: rvm
