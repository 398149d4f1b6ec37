# @package _global_
# Figure 3.2: boRVM-RL (Algorithm 1, SARSA) on the two-state problem, buffer size l in
# {0, 1, 2, 4, 10}; discount 0.99, epsilon-greedy; 10 runs. Arms: conf/arm/fig_3_2/.
# Claims: C-3.2-no-buffer-unstable, C-3.2-buffer-converges.
# Not given by the dissertation, chosen here: the run length (50 episodes of 50 steps,
# 2500 samples: the pilot's l = 4 runs reach ~1 reward per step by episode 30; each run
# costs ~5 s), the epsilon schedule (1 -> 0.01 over the run, decayed per episode, as
# fig-3.3), the start state (uniform over {0, 1} at every episode), the kernel width (arms).
defaults:
  - override /env: two_state
  - override /agent: online_sarsa
  - override /exploration: epsilon_greedy
  - override /arm: fig_3_2/l4

figure: fig-3.2
module: experiments.fig_3_2
caption: >-
  Figure 3.2: boRVM-RL (SARSA, Algorithm 1) on the two-state problem with buffer sizes
  l = 0, 1, 2, 4, 10; discount 0.99, epsilon-greedy 1 -> 0.01 over 50 episodes of 50 steps;
  mean reward per step of each learning episode, mean of 10 runs.

scales:
  paper: {runs: 10, n_episodes: 50, steps: 50}
  smoke: {runs: 2, n_episodes: 6, steps: 20}
scale: ${scales.${profile}}

agent:
  discount: 0.99
  n_episodes: ${scale.n_episodes}
  steps_per_episode: ${scale.steps}
  eval_every: 1          # exact, from both states: cheap
exploration:
  start: 1.0
  end: 0.01
  steps: ${scale.n_episodes}

hydra:
  sweeper:
    params:
      arm: fig_3_2/l0,fig_3_2/l1,fig_3_2/l2,fig_3_2/l4,fig_3_2/l10
      seed: range(${scale.runs})
      # the readings that can change this figure's claims (conf/reading/; primary first)
      reading: primary,guard_loose,beta_pooled,iterations_1000
