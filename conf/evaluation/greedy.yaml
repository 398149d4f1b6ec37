# After every minibatch: greedy episodes of the current target Q from fixed start states
# (drawn once from the env's own start distribution with start_seed: the same states for
# every arm and run). metric: steps to the goal (max_steps if never) or mean reward per step.
defaults:
  - evaluation_schema
  - _self_
n_start_states: 10
start_seed: 12345
max_steps: 1000
metric: steps
