# @package _global_
# Online GPTD: nu = 1e-5, eta = 0.1, sigma0 = 10, RBF gamma_k = 1e-5 (section 4.2.2).
defaults:
  - override /agent: online
  - override /fa: gptd
arm: gptd
fa:
  gamma: 1.0e-5
  nu: 1.0e-5
  eta: 0.1
  sigma0: 10.0
  discount: ${agent.discount}
agent:
  n_minibatches: ${scale.baseline_minibatches}
