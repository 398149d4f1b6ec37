# @package _global_
# Figure 4.9: the Q surface of the RVM-RL agents fig-4.3 trained, on a state grid (every
# seed of the same profile); nothing is trained here. Run fig-4.3 first.
defaults:
  - override /env: mountain_car
  - override /arm: fig_4_9/rvm

figure: fig-4.9
module: experiments.fig_4_9
source: fig-4.3
caption: >-
  Figure 4.9: the greedy action of the final RVM-RL agent of fig-4.3 over (position, velocity).
grid: 101

scales:
  paper: {runs: 10}
  smoke: {runs: 2}
scale: ${scales.${profile}}

hydra:
  sweeper:
    params:
      arm: fig_4_9/rvm
      seed: range(${scale.runs})
      # the source's readings that reach this figure's arms (through the agents it reads)
      reading: primary,tau_relative,target_last_rvm,transfer_latest,pilot_tuned,rv_calibrated
