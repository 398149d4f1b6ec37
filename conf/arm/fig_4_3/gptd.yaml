# @package _global_
# Online GPTD: accuracy threshold nu = 0.1, convergence threshold eta = 1e-4, initial std
# sigma0 = 0.1, RBF gamma_k = 0.01 (section 4.2.1).
defaults:
  - override /agent: online
  - override /fa: gptd
arm: gptd
fa:
  gamma: 0.01
  nu: 0.1
  eta: 1.0e-4
  sigma0: 0.1
  discount: ${agent.discount}
