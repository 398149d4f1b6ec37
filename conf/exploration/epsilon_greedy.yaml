# epsilon-greedy, epsilon = max(end, start * factor^t) per decay unit (episode or minibatch);
# give factor, or steps (then factor = (end/start)^(1/steps)). sbrl.policies.EpsilonGreedy.
defaults:
  - epsilon_greedy_schema
  - _self_
start: 1.0
end: 0.1
factor: null
steps: null
