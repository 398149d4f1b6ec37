# @package _global_
# A chain of 41 states (the dissertation's size 40), boRVM-RL, l = 10, with the kernel
# width fixed in states instead of relative to the chain: gamma_k = 30 ((n - 1) / 20)^2 =
# 120 gives neighbouring states k = 0.407, as gamma_k = 30 on the 21-state chain. Not a
# claim arm: the report shows it beside n41, since the dissertation gives no width and the
# two conventions disagree (pilots, seed 0, 500 episodes: 11 and 41 states optimal, 101
# states 93% of the optimum at the end).
defaults:
  - override /fa: orvm_rl
arm: n41_states
env:
  kwargs: {n_states: 41}
fa:
  gamma: 120.0
  buffer_size: 10
