# @package _global_
# A chain of 41 states (b = 20; the dissertation's size 40): boRVM-RL, l = 10, gamma_k = 30
# on inputs scaled as on the 21-state chain (fa.bounds [[0, -1], [20, 1]]): a kernel width
# fixed in states, neighbouring states k = 0.41 at every size (the primary reading; its
# alternative, a width relative to each chain: conf/reading/chain_kernel_relative.yaml).
defaults:
  - override /fa: orvm_rl
arm: n41
env:
  kwargs: {n_states: 41}
fa:
  gamma: 30.0
  bounds: [[0.0, -1.0], [20.0, 1.0]]
  buffer_size: 10
