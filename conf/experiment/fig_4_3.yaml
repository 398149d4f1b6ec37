# @package _global_
# Figure 4.3: mountain car learning curves, RVM-RL vs neural fitted Q (NN) vs GPTD.
# 200 minibatches of 1000 samples, discount 0.99, epsilon from 1 times 0.9885 per minibatch
# down to 0.1; 10 runs. Y axis: steps to reach the goal of greedy episodes from fixed start
# states after every minibatch (our protocol, see conf/evaluation/greedy.yaml).
defaults:
  - override /env: mountain_car
  - override /exploration: epsilon_greedy
  - override /evaluation: greedy
  - override /arm: fig_4_3/rvm

figure: fig-4.3
module: experiments.fig_4_3
caption: >-
  Figure 4.3: average steps to reach the goal in mountain car, RVM-RL vs neural fitted Q vs
  GPTD; 200 minibatches of 1000 samples, 10 runs, mean with 95% band. Evaluated by greedy
  episodes from 10 fixed start states after every minibatch (at most 1000 steps each).

scales:
  paper: {runs: 10, n_minibatches: 200, samples: 1000, n_start_states: 10, max_steps: 1000}
  smoke: {runs: 2, n_minibatches: 3, samples: 100, n_start_states: 2, max_steps: 200}
scale: ${scales.${profile}}

agent:
  discount: 0.99
  n_minibatches: ${scale.n_minibatches}
  samples_per_minibatch: ${scale.samples}
exploration:
  start: 1.0
  end: 0.1
  factor: 0.9885
evaluation:
  n_start_states: ${scale.n_start_states}
  max_steps: ${scale.max_steps}
  metric: steps

hydra:
  sweeper:
    params:
      arm: fig_4_3/rvm,fig_4_3/nn,fig_4_3/gptd
      seed: range(${scale.runs})
      # the readings that can change this figure's claims (conf/reading/; primary first)
      reading: primary,tau_relative,target_last_rvm,transfer_latest,nn_reinit,pilot_tuned,rv_calibrated
