# @package _global_
# Figure 6.3: mountain car with practice: fRVM-RL after random practice vs RVM-RL, neural
# fitted Q (NN) and GPTD. 200 minibatches of 1000 samples, discount 0.9 ("The reinforcement
# learning discount factor gamma is set to 0.9", read as the section's, for every arm), epsilon
# from 1 times 0.9885 per minibatch down to 0.1; 10 runs. Y axis: steps to the goal of greedy
# episodes from fig-4.3's fixed start states after every minibatch (conf/evaluation/greedy.yaml).
defaults:
  - override /env: mountain_car
  - override /exploration: epsilon_greedy
  - override /evaluation: greedy
  - override /arm: fig_6_3/frvm

figure: fig-6.3
module: experiments.fig_6_3
caption: >-
  Figure 6.3: average steps to reach the goal in mountain car, fRVM-RL after practice on 1000
  random states vs RVM-RL, neural fitted Q and GPTD; 200 minibatches of 1000 samples, 10 runs,
  mean with 95% band. Greedy episodes from 10 fixed start states after every minibatch.

scales:
  paper: {runs: 10, n_minibatches: 200, samples: 1000, practice_samples: 1000, n_start_states: 10, max_steps: 1000}
  smoke: {runs: 2, n_minibatches: 3, samples: 100, practice_samples: 60, n_start_states: 2, max_steps: 200}
scale: ${scales.${profile}}

agent:
  discount: 0.9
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
      arm: fig_6_3/frvm,fig_6_3/rvm,fig_6_3/nn,fig_6_3/gptd
      seed: range(${scale.runs})
      # the readings that can change this figure's claims (conf/reading/; primary first)
      reading: primary,practice_velocity_env,pilot_tuned,rv_calibrated
