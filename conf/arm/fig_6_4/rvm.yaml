# @package _global_
# RVM-RL (Algorithm 2) as fig-4.6's arm (conf/arm/fig_4_6/rvm.yaml: gamma_k = 1.0, c = 0.1, at
# most 100 iterations, tolerance 1e-5, tau 0.5), for this figure's 100 minibatches.
defaults:
  - /arm/fig_4_6@_global_: rvm
arm: rvm
agent:
  n_minibatches: ${scale.n_minibatches}
