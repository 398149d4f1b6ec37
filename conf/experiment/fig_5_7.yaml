# @package _global_
# Figure 5.7: the octopus arm with the goal alternating (4, 2) / (4, -2) every episode, the goal
# in the input (product kernel state x goal x action, §5.2.3), starting from the relevance
# vectors of two single-goal tasks trained first in the same job (one per goal); "the same
# parameters that we used for the previous single goal experiment" (fig-5.5's RV-sampling
# agent); 20 runs (§5.3). The tasks and the alternating run have 200 episodes each (not given).
# Claim: C-5.7-transfer.
defaults:
  - override /env: octopus_arm
  - override /agent: replay_rvm
  - override /exploration: epsilon_greedy
  # fig-5.5's agent, unchanged (conf/arm/fig_5_7/rv_sampling.yaml)
  - override /arm: fig_5_7/rv_sampling

figure: fig-5.7
module: experiments.fig_5_7
caption: >-
  Figure 5.7: the octopus arm with the goal alternating between (4, 2) and (4, -2) every
  episode, RVM-RL with RV sampling starting from the RVs of two single-goal tasks; total reward
  per episode, mean with the min–max band over runs.

scales:
  paper: {runs: 20, n_episodes: 200, task_episodes: 200, max_steps: 1000}
  smoke: {runs: 2, n_episodes: 4, task_episodes: 3, max_steps: 15}
scale: ${scales.${profile}}

env:
  kwargs:
    goals: [[4, 2], [4, -2]]   # in turn, one per episode ("every other episode"), (4, 2) first
    goal_in_obs: true          # "we added goal position in the state input"
agent:
  discount: 0.99
  n_episodes: ${scale.n_episodes}
  max_episode_steps: ${scale.max_steps}
  transfer_tasks: [[4, 2], [4, -2]]   # "We train for two goals separately"
  task_episodes: ${scale.task_episodes}
exploration:
  start: 1.0
  end: 0.01
  steps: ${scale.n_episodes}

hydra:
  sweeper:
    params:
      arm: fig_5_7/rv_sampling
      seed: range(${scale.runs})
      # the readings that can change this figure's claims (conf/reading/; primary first)
      reading: primary,arm_centred
