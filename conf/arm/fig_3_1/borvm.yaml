# @package _global_
# boRVM: the buffered online RVM with l = 25 candidates (section 3.1.1).
defaults:
  - override /fa: orvm
arm: borvm
fa:
  gamma: 0.1
  buffer_size: 25
