# @package _global_
# Figure 4.4: greedy trajectories from x = -0.3 of the agents fig-4.3 trained (every arm and
# seed of the same profile); nothing is trained here. Run fig-4.3 first.
defaults:
  - override /env: mountain_car
  - override /arm: fig_4_4/rvm

figure: fig-4.4
module: experiments.fig_4_4
source: fig-4.3
caption: >-
  Figure 4.4: position and velocity of the greedy policy from x = -0.3 (v = 0) for the final
  RVM-RL, NN and GPTD agents of fig-4.3 (at most 1000 steps).
start_state: [-0.3, 0.0]
max_steps: 1000

scales:
  paper: {runs: 10}
  smoke: {runs: 2}
scale: ${scales.${profile}}

hydra:
  sweeper:
    params:
      arm: fig_4_4/rvm,fig_4_4/nn,fig_4_4/gptd
      seed: range(${scale.runs})
      # the source's readings that reach this figure's arms (through the agents it reads)
      reading: primary,tau_relative,target_last_rvm,transfer_latest,nn_reinit,pilot_tuned,rv_calibrated
