# @package _global_
# RVM-RL: gamma_k = 1.0, c = 0.1, at most 100 iterations, tolerance 1e-5 (section 4.2.2).
# RMSE filter threshold tau (not given): 0.5 reward units, a generous bound on the
# 0/1-reward problem's Bellman targets.
defaults:
  - override /agent: fitted_q
  - override /fa: rvm
arm: rvm
fa:
  gamma: 1.0
  max_iter: 100
  tol: 1.0e-5
agent:
  n_minibatches: ${scale.rvm_minibatches}
  filter: rmse
  filter_threshold: 0.5
  blend: union
  blend_c: 0.1
  transfer: accumulated
