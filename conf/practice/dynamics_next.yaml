# @package agent.practice
# Practice on the dynamics with next-state targets (section 6.2.2: "we can use a simulation of a
# dynamic system to generate samples ... the next state or the difference"): L consecutive
# samples of episodes of uniformly random actions from the env's own start distribution
# (restarted on termination or after episode_steps; null: the env's registered limit); the
# targets are s'. One RVM per state dimension on (s, a) (sbrl.practice).
defaults:
  - practice_schema
  - _self_
mode: dynamics
target: next
n_samples: 100
episode_steps: null
gamma: ${fa.gamma}
max_iter: 100
tol: 1.0e-5
initial_weights: practice
