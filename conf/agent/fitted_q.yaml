# Minibatch fitted Q (Algorithm 2): RVM-RL with the snapshot heuristics, or neural fitted Q
# with warm_start, filter accept_all, blend replace, transfer none. sbrl.agents.fitted_q.
defaults:
  - fitted_q_schema
  - _self_
discount: 0.99
n_minibatches: 200
samples_per_minibatch: 1000
warm_start: false
filter: rmse
filter_threshold: 1.0
blend: union
blend_c: 1.0
transfer: accumulated
