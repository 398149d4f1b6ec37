# @package _global_
# Figure 4.7: a greedy 1000-step pole-balancing trajectory of the RVM-RL agents fig-4.6
# trained (every seed of the same profile); nothing is trained here. Run fig-4.6 first.
defaults:
  - override /env: pole_balancing
  - override /arm: fig_4_7/rvm

figure: fig-4.7
module: experiments.fig_4_7
source: fig-4.6
caption: >-
  Figure 4.7: cart position and pole angle over 1000 greedy steps of the final RVM-RL agent
  of fig-4.6.
max_steps: 1000

scales:
  paper: {runs: 10}
  smoke: {runs: 2}
scale: ${scales.${profile}}

hydra:
  sweeper:
    params:
      arm: fig_4_7/rvm
      seed: range(${scale.runs})
      # the source's readings that reach this figure's arms (through the agents it reads)
      reading: primary,tau_relative,target_last_rvm,transfer_latest,discard_zero
