# The fast sequential RVM (Tipping & Faul 2003): sbrl.fa.RVM. Schema: sbrl.config.RVMConf.
defaults:
  - rvm_schema
  - _self_
gamma: 1.0      # RBF kernel width, k(x, x') = exp(-gamma ||x~ - x'~||^2) on normalised x~
bounds: null    # [lower, upper] of the inputs for the normalisation; null = raw inputs
max_iter: 100   # the dissertation's maximum number of iterations
tol: 1.0e-5     # the dissertation's tolerance
