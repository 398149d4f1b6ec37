# @package _global_
# Figure 3.4: the continuous 1-D marble, moRVM-RL (l = 10, SARSA, Algorithm 1) with
# epsilon-greedy (1 -> 0.1) and with softmax (temperature 3 -> 0.005), vs online GPTD
# (GPSARSA, accuracy threshold nu = 0.01); 500 episodes of 500 steps, discount 0.99, 10 runs.
# Arms: conf/arm/fig_3_4/. Claims: C-3.4-morvm-learns, C-3.4-sparse, C-3.4-gptd-fails.
# The walls are absorbing, as the dissertation's equations read (sbrl/Marble-v0 default).
# Greedy evaluation every 10 episodes from 10 fixed start states (x ~ U(-5, 5), v = 0).
defaults:
  - override /env: marble
  - override /agent: online_sarsa
  - override /evaluation: greedy
  - override /arm: fig_3_4/morvm_egreedy

figure: fig-3.4
module: experiments.fig_3_4
caption: >-
  Figure 3.4: moRVM-RL (l = 10) with epsilon-greedy (1 -> 0.1) and softmax (3 -> 0.005) vs
  online GPTD (nu = 0.01) on the continuous marble problem; 500 episodes of 500 steps; mean
  reward per step of each learning episode, mean of 10 runs with a +-1 std band.

scales:
  paper: {runs: 10, n_episodes: 500, steps: 500, eval_every: 10, n_start_states: 10}
  smoke: {runs: 2, n_episodes: 3, steps: 30, eval_every: 1, n_start_states: 2}
scale: ${scales.${profile}}

agent:
  discount: 0.99
  n_episodes: ${scale.n_episodes}
  steps_per_episode: ${scale.steps}
  eval_every: ${scale.eval_every}
exploration:
  steps: ${scale.n_episodes}   # start and end: the arm's selection
evaluation:
  n_start_states: ${scale.n_start_states}
  max_steps: ${scale.steps}
  metric: mean_reward

hydra:
  sweeper:
    params:
      arm: fig_3_4/morvm_egreedy,fig_3_4/morvm_softmax,fig_3_4/gptd
      seed: range(${scale.runs})
      # the readings that can change this figure's claims (conf/reading/; primary first)
      reading: primary,guard_loose,walls_clipped
