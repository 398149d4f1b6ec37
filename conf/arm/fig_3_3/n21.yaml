# @package _global_
# A chain of 21 states (b = 10; the dissertation's size 20): boRVM-RL, l = 10, gamma_k = 30
# on inputs standardised by the chain's bounds (pilots: conf/experiment/fig_3_3.yaml).
defaults:
  - override /fa: orvm_rl
arm: n21
env:
  kwargs: {n_states: 21}
fa:
  gamma: 30.0
  buffer_size: 10
