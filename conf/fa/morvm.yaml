# Multivariate online RVM (moRVM, section 3.1.2): one boRVM per output sharing beta.
defaults:
  - morvm_schema
  - _self_
gamma: 1.0
bounds: null
max_iter: 100
tol: 1.0e-5
buffer_size: 0
n_outputs: null
