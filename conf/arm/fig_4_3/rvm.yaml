# @package _global_
# RVM-RL (Algorithm 2): RBF kernel on normalised (state, action), gamma_k = 0.1, c = 1.0,
# at most 100 iterations, tolerance 1e-5 (section 4.2.1). The RMSE filter's threshold tau is
# not given in the dissertation; ours rejects minibatch RVMs whose training RMSE exceeds 1.5
# reward units (about twice the typical training RMSE of pilot runs).
defaults:
  - override /agent: fitted_q
  - override /fa: rvm
arm: rvm
fa:
  gamma: 0.1
  max_iter: 100
  tol: 1.0e-5
agent:
  filter: rmse
  filter_threshold: 1.5
  blend: union
  blend_c: 1.0
  transfer: accumulated
