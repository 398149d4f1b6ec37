# @package _global_
# Figure 5.5: the octopus arm (10 compartments, base fixed, 30 activations in [0, 1], 88-D state),
# goal (4, 2); -0.01 per step, +10 on touching the goal, at most 1000 steps; 200 episodes, epsilon
# 1 -> 0.01 exponentially (per episode); 10 runs (§5.3). Arms: conf/arm/fig_5_5/.
# Claims: C-5.5-converges, C-5.5-reaches-goal, C-5.5-cheap-search.
defaults:
  - override /env: octopus_arm
  - override /agent: replay_rvm
  - override /exploration: epsilon_greedy
  - override /arm: fig_5_5/rv_sampling

figure: fig-5.5
module: experiments.fig_5_5
caption: >-
  Figure 5.5: the octopus arm reaching the goal (4, 2): steps and total reward per episode of
  RVM-RL with one RVM, relevant experience replay and RV sampling, beside a network with
  gradient action search; mean with the min–max band over runs.

scales:
  paper: {runs: 10, n_episodes: 200, max_steps: 1000}
  smoke: {runs: 2, n_episodes: 3, max_steps: 15}
scale: ${scales.${profile}}

agent:
  discount: 0.99
  n_episodes: ${scale.n_episodes}
  max_episode_steps: ${scale.max_steps}
exploration:
  start: 1.0
  end: 0.01
  steps: ${scale.n_episodes}

hydra:
  sweeper:
    params:
      arm: fig_5_5/rv_sampling,fig_5_5/nn_gradient,fig_5_5/rv_gradient
      seed: range(${scale.runs})
      # the readings that can change this figure's claims (conf/reading/; primary first)
      reading: primary,rvm_bias,arm_centred
