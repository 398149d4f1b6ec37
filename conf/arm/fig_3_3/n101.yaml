# @package _global_
# A chain of 101 states (b = 50; the dissertation's size 100): boRVM-RL, l = 10, gamma_k = 30
# on inputs scaled as on the 21-state chain (fa.bounds [[0, -1], [20, 1]]): a kernel width
# fixed in states, neighbouring states k = 0.41 at every size (the primary reading; its
# alternative, a width relative to each chain: conf/reading/chain_kernel_relative.yaml).
defaults:
  - override /fa: orvm_rl
arm: n101
env:
  kwargs: {n_states: 101}
fa:
  gamma: 30.0
  bounds: [[0.0, -1.0], [20.0, 1.0]]
  buffer_size: 10
