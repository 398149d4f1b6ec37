# @package _global_
# A chain of 101 states (b = 50; the dissertation's size 100), boRVM-RL with l = 10.
# Kernel: RBF on (state index, action) standardised by the bounds (sbrl.kernels), gamma_k =
# 30: neighbouring states of the 21-state chain have k = 0.4, the three actions are
# independent (k = e^-90). beta from the stored samples only (fa.beta_memory = 0, the orvm_rl
# default; OnlineRVM docstring). Pilots (seed 0, 500 episodes, epsilon 1 -> 0.01 over 500):
# 21 states, greedy policy at the end 0.896 of 0.896 with gamma_k = 10 and 30; 41 states,
# 0.935 of 0.935 with 30, 0.003 with 10 (beta collapsed); gamma_k = 100 (near tabular)
# oscillates between 0.45 and 0.90 on 21 states. With the earlier beta pooled over every
# forgotten residual (fa.beta_memory = null) all widths lost their RVs (report notes).
defaults:
  - override /fa: orvm_rl
arm: n101
env:
  kwargs: {n_states: 101}
fa:
  gamma: 30.0
  buffer_size: 10
