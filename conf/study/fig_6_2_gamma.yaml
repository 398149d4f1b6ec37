# @package _global_
# The kernel width gamma_k of fig-6.2's two RVMs. The text gives gamma_k = 0.06 for
# this figure; this study asks how C-6.2-fixed-fit and the full RVM's basis count move with it.
defaults:
  - override /experiment: fig_6_2

study:
  name: fig_6_2_gamma
  version: 1
  parameters: [fa.gamma]
  claims: [C-6.2-fixed-fit]
  diagnostic: {metric: final_n_rv, arm: rvm}   # the full RVM's basis count at each width

hydra:
  sweeper:
    params:
      arm: fig_6_2/frvm,fig_6_2/rvm
      seed: range(100,105)
      reading: primary
      fa.gamma: 0.006,0.02,0.06,0.2,0.6
