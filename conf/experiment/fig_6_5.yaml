# @package _global_
# Figure 6.5: the RBF kernel width gamma_k and three practice options on pole balancing,
# 10 runs per gamma_k value: (a) random sampling, (b) dynamic sampling with next-state
# targets, (c) dynamic sampling with state-change targets; plotted against gamma_k: the bases
# after practice, the active bases after RL (|w| > 1e-5) and the mean area under the reward
# curve. The text gives neither the gamma_k values nor the practice size nor the RL run; our
# choices: gamma_k in {0.01, 0.1, 1, 5, 20} (20 is fig-6.4's; 5 values on a log scale over the
# range where practice goes from a handful of bases to nearly every sample), 100 practice
# samples for every option (fig-6.4's L), fRVM-RL as fig-6.4's (100 minibatches of 1000,
# discount 0.99, epsilon 1 -> 0.1 by 0.9332, greedy 1000-step episodes from 3 fixed starts).
defaults:
  - override /env: pole_balancing
  - override /exploration: epsilon_greedy
  - override /evaluation: greedy
  - override /arm: fig_6_5/dynamics_change

figure: fig-6.5
module: experiments.fig_6_5
caption: >-
  Figure 6.5: the effect of gamma_k with three practice options on pole balancing (random
  sampling; dynamics, next-state targets; dynamics, state-change targets): bases after
  practice, active bases after fRVM-RL and the area under the reward curve, 10 runs per value.

scales:
  paper: {runs: 10, n_minibatches: 100, samples: 1000, practice_samples: 100, n_start_states: 3, max_steps: 1000,
          gammas: "0.01,0.1,1.0,5.0,20.0"}
  smoke: {runs: 2, n_minibatches: 3, samples: 100, practice_samples: 30, n_start_states: 1, max_steps: 100,
          gammas: "20.0"}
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
      arm: fig_6_5/random,fig_6_5/dynamics_next,fig_6_5/dynamics_change
      fa.gamma: ${scale.gammas}
      seed: range(${scale.runs})
      # the readings that can change this figure's claims (conf/reading/; primary first):
      # practice_from_starts changes the dynamics options only
      reading: primary,practice_from_starts
