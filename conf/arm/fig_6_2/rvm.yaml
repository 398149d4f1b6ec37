# @package _global_
# The full RVM (bases chosen by the fast sequential algorithm) with fig-6.2's kernel.
defaults:
  - override /fa: rvm
arm: rvm
fa:
  gamma: 0.06
  tol: 1.0e-3
