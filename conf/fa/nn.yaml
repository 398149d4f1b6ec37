# Neural fitted Q's network: tanh hidden layers, linear output, trained by scaled conjugate
# gradient (Moller 1993) for a few iterations per minibatch, warm-started. sbrl.fa.nn.
defaults:
  - nn_schema
  - _self_
hidden: [20, 20]
scg_iterations: 20
bounds: null      # set from the env by the agent (inputs mapped to [-1, 1])
warm_start: true
