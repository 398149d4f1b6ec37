# @package _global_
# A chain of 101 states (b = 50; the dissertation's size 100): boRVM-RL, l = 10, gamma_k = 30
# on inputs standardised by the chain's bounds (pilots: conf/experiment/fig_3_3.yaml).
defaults:
  - override /fa: orvm_rl
arm: n101
env:
  kwargs: {n_states: 101}
fa:
  gamma: 30.0
  buffer_size: 10
