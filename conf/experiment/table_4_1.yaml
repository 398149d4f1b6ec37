# @package _global_
# Table 4.1: number of support vectors of the actor-critic SVR-RL agent (ref. [62]) vs
# relevance vectors of RVM-RL on mountain car, 10 runs (mean, median, min, max). The SVR
# agent is trained here; the RV counts are read from fig-4.3's rvm arm (same profile).
# Protocol of fig-4.3: chunks of 1000 samples, discount 0.99, greedy evaluation from 10
# fixed start states after every chunk. Exploration: the actor's Gibbs softmax, its
# temperature decayed like fig-4.3's epsilon (from 1, x0.9885 per minibatch, floor 0.1).
# Budget: our AOSVR costs ~2 s per 1000-step minibatch (two SVR updates per step), so the
# paper profile learns for 30 minibatches (~2.5 min per run, the sweep within ~30 min of one
# core) instead of 200; agent.n_minibatches=200 runs the full protocol (~15 min per run).
defaults:
  - override /env: mountain_car
  - override /exploration: softmax
  - override /evaluation: greedy
  - override /arm: table_4_1/svr_ac

figure: table-4.1
module: experiments.table_4_1
caption: >-
  Table 4.1: number of support vectors of actor-critic SVR-RL and relevance vectors of
  RVM-RL in mountain car, final counts over 10 runs (mean, median, min, max), ours beside
  the dissertation's; with the growth of the SV counts over minibatches.

scales:
  paper: {runs: 10, n_minibatches: 30, samples: 1000, n_start_states: 10, max_steps: 1000}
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
      arm: table_4_1/svr_ac
      seed: range(${scale.runs})
