# @package _global_
# fRVM-RL after random practice on CarRacing-v3 (section 6.3.3; no parameter given, ours): states
# are the 96 x 96 frame as 12 x 12 grey-level block averages in [0, 1] (sbrl.envs.box2d); practice on
# L = 300 consecutive samples of one random-action episode from the start (the car stays near it),
# state-change targets, one RVM per feature (144), at most 100 iterations; then fRVM-RL on the union
# of their RVs, c = 0.2, fRVM at most 10 iterations. gamma_k = 1/145 (0.0069): the squared distance
# between standardised inputs grows with their 145 dimensions, so gamma_k = 1 per dimension (our
# choice). Greedy evaluation: 1 seeded reset (track), at most 1000 steps (the registered limit: a lap).
# Few minibatches (15 of 1000 samples): a step renders the frame (~12 ms of CPU per step measured
# over a whole run), so a paper run is ~6.5 min of one core (1600 practice and replay steps, per
# minibatch 1000 collecting and 1000 evaluating).
defaults:
  - override /env: car_racing
  - override /agent: frvm_rl
  - override /fa: frvm
  - override /practice: dynamics_change
arm: car_racing
fa:
  gamma: 0.0069
  max_iter: 10
  tol: 1.0e-5
agent:
  blend_c: 0.2
  n_minibatches: ${scale.cr_minibatches}
  samples_per_minibatch: ${scale.cr_samples}
  practice:
    n_samples: ${scale.cr_practice}
exploration:
  steps: ${scale.cr_decay}
evaluation:
  n_start_states: ${scale.cr_starts}
  max_steps: ${scale.cr_max_steps}
