# @package _global_
# Figure 4.8: the Q surface of the RVM-RL agents fig-4.3 trained, on a state grid (every
# seed of the same profile); nothing is trained here. Run fig-4.3 first.
defaults:
  - override /env: mountain_car
  - override /arm: fig_4_8/rvm

figure: fig-4.8
module: experiments.fig_4_8
source: fig-4.3
caption: >-
  Figure 4.8: Q contours of each action over (position, velocity) with the relevance vectors (white dots) of the final RVM-RL agent of fig-4.3.
grid: 101

scales:
  paper: {runs: 10}
  smoke: {runs: 2}
scale: ${scales.${profile}}

hydra:
  sweeper:
    params:
      arm: fig_4_8/rvm
      seed: range(${scale.runs})
      # the source's readings that reach this figure's arms (through the agents it reads)
      reading: primary,tau_relative,target_last_rvm,transfer_latest,pilot_tuned,rv_calibrated
