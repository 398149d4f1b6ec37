# @package _global_
# Figure 5.6: the muscle activations stored in the final RVs of the RV-sampling agents fig-5.5
# trained (every seed of the same profile), and their greedy arm from the start pose (at most
# 1000 steps, drawn); nothing is trained here. Run fig-5.5 first.
# Claim: C-5.6-core-actions.
defaults:
  - override /env: octopus_arm
  - override /arm: fig_5_6/rv_sampling

figure: fig-5.6
module: experiments.fig_5_6
source: fig-5.5
caption: >-
  Figure 5.6: the distinct muscle patterns (dorsal, transverse and ventral activation of each
  of the 10 compartments) among the actions of the final relevance vectors of fig-5.5's
  RV-sampling agent, and its greedy arm reaching the goal.

scales:
  paper: {runs: 10, max_steps: 1000}
  smoke: {runs: 2, max_steps: 15}
scale: ${scales.${profile}}
max_steps: ${scale.max_steps}

hydra:
  sweeper:
    params:
      arm: fig_5_6/rv_sampling
      seed: range(${scale.runs})
      # the source's readings that reach this figure's arms (through the agents it reads)
      reading: primary,rvm_bias,arm_centred
