# @package _global_
# moRVM: a set of boRVMs (l = 25), one per output, sharing beta (section 3.1.2), on a 2-D
# output: sinc and a damped cosine (our choice; the dissertation does not name the second).
defaults:
  - override /fa: morvm
arm: morvm
fa:
  gamma: 0.1
  buffer_size: 25
  n_outputs: 2
data:
  outputs: [sinc, damped_cos]
