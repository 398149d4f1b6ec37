# @package _global_
# Figure 4.6: pole balancing learning curves, RVM-RL vs NN vs GPTD. 1000-sample minibatches,
# discount 0.99, epsilon from 1 times 0.9332 per minibatch (floor 0.01: our choice, the text
# gives none). RVM-RL learns for 100 minibatches; NN and GPTD for 200 (the text's "also at
# 200"): their first 100 minibatches are exactly a 100-minibatch run, so one run gives both.
# Y axis: average reward per step of greedy 1000-step episodes from fixed start states.
defaults:
  - override /env: pole_balancing
  - override /exploration: epsilon_greedy
  - override /evaluation: greedy
  - override /arm: fig_4_6/rvm

figure: fig-4.6
module: experiments.fig_4_6
caption: >-
  Figure 4.6: average reward per step in pole balancing (1 = balanced throughout), RVM-RL
  (100 minibatches) vs NN and GPTD (200 minibatches) of 1000 samples; 10 runs, mean with
  95% band. Greedy 1000-step episodes from 3 fixed start states after every minibatch.

scales:
  paper: {runs: 10, rvm_minibatches: 100, baseline_minibatches: 200, samples: 1000, n_start_states: 3, max_steps: 1000}
  smoke: {runs: 2, rvm_minibatches: 2, baseline_minibatches: 3, samples: 100, n_start_states: 1, max_steps: 100}
scale: ${scales.${profile}}

agent:
  discount: 0.99
  samples_per_minibatch: ${scale.samples}
exploration:
  start: 1.0
  end: 0.01
  factor: 0.9332
evaluation:
  n_start_states: ${scale.n_start_states}
  max_steps: ${scale.max_steps}
  metric: mean_reward

hydra:
  sweeper:
    params:
      arm: fig_4_6/rvm,fig_4_6/nn,fig_4_6/gptd
      seed: range(${scale.runs})
      # the readings that can change this figure's claims (conf/reading/; primary first)
      reading: primary,tau_relative,target_last_rvm,transfer_latest,discard_zero,nn_reinit
