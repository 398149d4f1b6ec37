# Softmax (Boltzmann) selection, temperature = max(end, start * factor^t). sbrl.policies.Softmax.
defaults:
  - softmax_schema
  - _self_
start: 3.0
end: 0.005
factor: null
steps: null
