# @package _global_
# A chain of 41 states (b = 20; the dissertation's size 40), boRVM-RL with l = 10.
# Kernel: RBF on (state index, action) standardised by the bounds (sbrl.kernels),
# gamma_k = 100: Q generalises over a few neighbouring states and the three actions are
# practically independent, so Q can switch at the goal. Pilot on 21 states (20 episodes of 500
# steps, seed 0): with the OnlineRVM's own beta every width tried (1, 10, 100) ends with 0
# RVs (see the report notes); with a fixed beta = 100 (fa.fit_beta=false fa.beta_init=100)
# gamma_k = 100 reaches the optimal greedy policy, gamma_k = 10 only 48% of the optimum.
defaults:
  - override /fa: orvm_rl
arm: n41
env:
  kwargs: {n_states: 41}
fa:
  gamma: 100.0
  buffer_size: 10
