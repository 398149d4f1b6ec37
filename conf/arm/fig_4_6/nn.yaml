# @package _global_
# Neural fitted Q: two tanh layers of 10 units, 80 SCG iterations per minibatch (4.2.2).
defaults:
  - override /agent: fitted_q
  - override /fa: nn
arm: nn
fa:
  hidden: [10, 10]
  scg_iterations: 80
agent:
  n_minibatches: ${scale.baseline_minibatches}
  warm_start: true
  filter: accept_all
  blend: replace
  transfer: none
