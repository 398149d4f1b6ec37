# @package _global_
# Neural fitted Q: 3 inputs, two tanh layers of 20, one linear output; 20 SCG iterations per
# minibatch, warm-started (section 4.2.1). No filter, no transfer: the network is the target.
defaults:
  - override /agent: fitted_q
  - override /fa: nn
arm: nn
fa:
  hidden: [20, 20]
  scg_iterations: 20
agent:
  warm_start: true
  filter: accept_all
  blend: replace
  transfer: none
