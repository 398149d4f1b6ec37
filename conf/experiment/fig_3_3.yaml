# @package _global_
# Figure 3.3: boRVM-RL (l = 10, SARSA, Algorithm 1) on the discrete chain of growing size;
# 500 episodes of 500 steps, epsilon-greedy 1 -> 0.01 (exponential, per episode), discount
# 0.99; 10 runs. Arms: conf/arm/fig_3_3/ (sizes 11, 21, 41, 101: the env needs an odd number
# 2b + 1 of states, so the dissertation's 10, 20, 40, 100 become b = 5, 10, 20, 50).
# Claims: C-3.3-small-learn, C-3.3-large-oscillates. The chain's ends are absorbing, as the
# dissertation's transition equation reads (sbrl/Chain-v0 absorbing_ends=True, the default).
# The FA (set by each arm: the experiment's values would override the arm's): boRVM-RL,
# l = 10, RBF on (state index, action) scaled as on the 21-state chain (a width fixed in
# states, neighbour k = 0.41 at every size: the primary reading; chain_kernel_relative
# standardises by each chain's bounds), gamma_k = 30 (the three actions are independent,
# k = e^-90 between them); beta from the stored samples only (fa.beta_memory = 0, the
# orvm_rl default; OnlineRVM docstring).
# Pilots (seed 0, 500 episodes, epsilon 1 -> 0.01 over 500): 21 states, greedy policy at the
# end 0.896 of 0.896 with gamma_k = 10 and 30; 41 states, 0.935 of 0.935 with 30, 0.003 with
# 10 (beta collapsed); gamma_k = 100 (near tabular) oscillates between 0.45 and 0.90 on 21
# states. With the earlier beta pooled over every forgotten residual (fa.beta_memory = null)
# all widths lost their RVs (report notes).
defaults:
  - override /env: chain
  - override /agent: online_sarsa
  - override /exploration: epsilon_greedy
  - override /arm: fig_3_3/n21

figure: fig-3.3
module: experiments.fig_3_3
caption: >-
  Figure 3.3: boRVM-RL (l = 10) on chains of 11, 21, 41 and 101 states (the dissertation's
  sizes 10, 20, 40, 100); 500 episodes of 500 steps, epsilon-greedy 1 -> 0.01; mean reward
  per step of each learning episode relative to the optimum, mean of 10 runs.

scales:
  paper: {runs: 10, n_episodes: 500, steps: 500, eval_every: 10}
  smoke: {runs: 2, n_episodes: 3, steps: 30, eval_every: 1}
scale: ${scales.${profile}}

agent:
  discount: 0.99
  n_episodes: ${scale.n_episodes}
  steps_per_episode: ${scale.steps}
  eval_every: ${scale.eval_every}
exploration:
  start: 1.0
  end: 0.01
  steps: ${scale.n_episodes}

hydra:
  sweeper:
    params:
      arm: fig_3_3/n11,fig_3_3/n21,fig_3_3/n41,fig_3_3/n101
      seed: range(${scale.runs})
      # the readings that can change this figure's claims (conf/reading/; primary first).
      # guard_loose is left out for the budget (this is the costliest figure): under the
      # primary kernel (neighbouring states k = 0.41) two neighbouring states' design columns
      # are far from collinear (cosine about sqrt(0.41) = 0.64 over a dense set of rows; the
      # audit's near-duplicates were neighbours under the relative kernel, cosine 0.994)
      reading: primary,chain_kernel_relative
