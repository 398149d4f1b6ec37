# @package _global_
# oRVM: the online RVM without a buffer (section 3.1).
defaults:
  - override /fa: orvm
arm: orvm
fa:
  gamma: 0.1        # RBF width on raw x (Tipping's sinc width r = 3 gives 1/r^2 = 0.11)
  buffer_size: 0
