# @package agent.practice
# Practice on the dynamics with state-change targets (section 6.2.2; fig-6.4's "we use dynamic
# simulation and train an RVM to predict state changes"): as dynamics_next (random-action
# episodes from the env's start distribution), the targets s' - s. One RVM per state
# dimension on (s, a) (sbrl.practice).
defaults:
  - practice_schema
  - _self_
mode: dynamics
target: change
n_samples: 100
episode_steps: null
gamma: ${fa.gamma}
max_iter: 100
tol: 1.0e-5
initial_weights: practice
