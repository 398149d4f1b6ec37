# @package _global_
# A chain of 41 states (b = 20; the dissertation's size 40): boRVM-RL, l = 10, gamma_k = 30
# on inputs standardised by the chain's bounds (pilots: conf/experiment/fig_3_3.yaml).
defaults:
  - override /fa: orvm_rl
arm: n41
env:
  kwargs: {n_states: 41}
fa:
  gamma: 30.0
  buffer_size: 10
