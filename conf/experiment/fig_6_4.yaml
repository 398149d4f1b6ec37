# @package _global_
# Figure 6.4: pole balancing with practice: fRVM-RL after practice on 100 dynamics samples vs
# RVM-RL, neural fitted Q (NN) and GPTD. "All tests share the discount factor 0.99 and decrease
# epsilon from 1.0 to 0.1 exponentially": the factor is not given; chapter 4's pole factor
# 0.9332 per minibatch (floor 0.1 reached at minibatch 34; our choice). 100 minibatches of 1000
# samples for every arm; 10 runs (not stated for this figure; fig-6.3's number). Y axis: average
# reward per step of greedy 1000-step episodes from fig-4.6's fixed start states.
defaults:
  - override /env: pole_balancing
  - override /exploration: epsilon_greedy
  - override /evaluation: greedy
  - override /arm: fig_6_4/frvm

figure: fig-6.4
module: experiments.fig_6_4
caption: >-
  Figure 6.4: average reward per step in pole balancing (1 = balanced throughout), fRVM-RL after
  practice on 100 dynamics samples vs RVM-RL, NN and GPTD; 100 minibatches of 1000 samples, 10
  runs, mean with 95% band. Greedy 1000-step episodes from 3 fixed start states after every minibatch.

scales:
  paper: {runs: 10, n_minibatches: 100, samples: 1000, practice_samples: 100, n_start_states: 3, max_steps: 1000}
  smoke: {runs: 2, n_minibatches: 3, samples: 100, practice_samples: 30, n_start_states: 1, max_steps: 100}
scale: ${scales.${profile}}

agent:
  discount: 0.99
  n_minibatches: ${scale.n_minibatches}
  samples_per_minibatch: ${scale.samples}
exploration:
  start: 1.0
  end: 0.1
  factor: 0.9332
evaluation:
  n_start_states: ${scale.n_start_states}
  max_steps: ${scale.max_steps}
  metric: mean_reward

hydra:
  sweeper:
    params:
      arm: fig_6_4/frvm,fig_6_4/rvm,fig_6_4/nn,fig_6_4/gptd
      seed: range(${scale.runs})
      # the readings that can change this figure's claims (conf/reading/; primary first)
      reading: primary,practice_from_starts,rv_calibrated
