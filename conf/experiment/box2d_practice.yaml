# @package _global_
# Section 6.3.3 (no figure): fRVM-RL after random practice on gymnasium's LunarLander-v3 and
# CarRacing-v3 (discrete actions; the text's LunarLander-v2 and CarRacing-v0), a negative result.
# No parameter is given; ours (experiments/box2d_practice.py, each arm's yaml): practice is the
# dynamics mode with uniformly random actions (these envs have no settable state, so the text's
# random practice can only be a random policy), state-change targets; fRVM-RL gamma_k = 1 (CarRacing
# 1/145: one unit per input), c = 0.2, discount 0.99, epsilon 1 -> 0.1 exponentially over the run,
# minibatches of 1000 samples. After every minibatch: greedy episodes from fixed reset seeds (the
# envs cannot be reset into a given state), metric: their mean return. 5 runs per arm.
defaults:
  - override /exploration: epsilon_greedy
  - override /evaluation: greedy
  - override /arm: box2d_practice/lunar_lander

figure: box2d-practice
module: experiments.box2d_practice
caption: >-
  Section 6.3.3: greedy return of fRVM-RL after random-action practice on LunarLander-v3 and
  CarRacing-v3 (discrete actions); minibatches of 1000 samples, 5 runs per env, mean with 95% band.

# ll_*: LunarLander, cr_*: CarRacing; *_decay: minibatches over which epsilon falls 1 -> 0.1
# (n_minibatches - 1: the last minibatch collects with 0.1)
scales:
  paper: {runs: 5, ll_samples: 1000, cr_samples: 1000,
          ll_minibatches: 200, ll_decay: 199, ll_practice: 1000, ll_starts: 5, ll_max_steps: 1000,
          cr_minibatches: 15, cr_decay: 14, cr_practice: 300, cr_starts: 1, cr_max_steps: 1000}
  smoke: {runs: 2, ll_samples: 60, cr_samples: 20,
          ll_minibatches: 2, ll_decay: 1, ll_practice: 40, ll_starts: 1, ll_max_steps: 100,
          cr_minibatches: 2, cr_decay: 1, cr_practice: 10, cr_starts: 1, cr_max_steps: 10}
scale: ${scales.${profile}}

agent:
  discount: 0.99
exploration:
  start: 1.0
  end: 0.1
evaluation:
  metric: return

hydra:
  sweeper:
    params:
      arm: box2d_practice/lunar_lander,box2d_practice/car_racing
      seed: range(${scale.runs})
      reading: primary
