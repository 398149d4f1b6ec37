# An online agent (GPTD) updated at every step; the run is cut into minibatch-sized chunks
# only to evaluate it on the same schedule as the minibatch agents.
defaults:
  - online_schema
  - _self_
discount: 0.99
n_minibatches: 200
samples_per_minibatch: 1000
