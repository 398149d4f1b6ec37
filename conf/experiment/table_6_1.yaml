# @package _global_
# Table 6.1 and Figure 6.6: predicting the success of practice. 100 runs of practice +
# fRVM-RL on pole balancing as fig-6.4's (the text: "100 practice and fRVM-RL samples"; its
# parameters are not restated, so fig-6.4's); per run the 12 features (each state
# dimension's practice RMSE, variance and log likelihood) and the label "mean reward > 0.9".
# The classifiers (LDA, QDA, linear and nonlinear logistic regression) are fitted in the
# report (experiments/table_6_1.py), from the runs' logged practice metrics.
defaults:
  - override /env: pole_balancing
  - override /exploration: epsilon_greedy
  - override /evaluation: greedy
  - override /arm: table_6_1/frvm

figure: table-6.1
module: experiments.table_6_1
caption: >-
  Table 6.1 and Figure 6.6: 100 practice + fRVM-RL runs on pole balancing; each practice's
  12 features (per state dimension: RMSE, variance, log likelihood) against the run's average
  reward, and four classifiers predicting a mean reward above 0.9 from them.

scales:
  paper: {runs: 100, n_minibatches: 100, samples: 1000, practice_samples: 100, n_start_states: 3, max_steps: 1000}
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
      arm: table_6_1/frvm
      seed: range(${scale.runs})
