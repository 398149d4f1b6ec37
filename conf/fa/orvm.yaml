# Online RVM (section 3.1): sbrl.fa.OnlineRVM; buffer_size 0 is oRVM, l > 0 is boRVM.
defaults:
  - orvm_schema
  - _self_
gamma: 1.0
bounds: null
max_iter: 100
tol: 1.0e-5
buffer_size: 0
