# @package _global_
# boRVM-RL with a buffer of l = 1 non-RV candidates (section 3.1.1).
# Kernel: RBF on (s, a) standardised by the bounds (sbrl.kernels), gamma_k = 1: neighbouring
# state-action pairs are sqrt(12) standard units apart, k = e^-12 (nearly tabular). Pilot (3 seeds, 50 x 50 steps, l in {0, 4}): gamma_k = 0.1 is too
# smooth (l = 4: 1 of 3 runs ends with a wrong greedy policy), gamma_k = 1 and 10 learn the
# optimal policy with l = 4 in 3/3 runs; 1 is kept (the smallest that learns).
defaults:
  - override /fa: orvm_rl
arm: l1
fa:
  gamma: 1.0
  buffer_size: 1
