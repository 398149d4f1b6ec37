# Online sparse GPTD (Engel, Mannor & Meir 2003/2005) with the ALD dictionary. sbrl.fa.gptd.
defaults:
  - gptd_schema
  - _self_
gamma: 0.01       # RBF gamma_k on normalised state-action inputs
bounds: null      # set from the env by the agent
nu: 0.1           # ALD accuracy threshold
sigma0: 0.1       # noise standard deviation
eta: 1.0e-4       # convergence threshold (reported; does not change learning)
discount: 0.99
method: deterministic
