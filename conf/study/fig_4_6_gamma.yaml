# @package _global_
# The width of RVM-RL's kernel over pole balancing's normalised (state, action) inputs.
# The text gives gamma_k = 1.0 ("gamma_k = 1.0 was the best from our pilot tests", section
# 4.2.2) but not how the inputs were scaled; scaling the normalised inputs by s multiplies
# gamma_k by s^2, so this grid over gamma_k (two decades, centred on the published 1.0) is the
# study of the unreported input scaling. It asks whether some scaling makes RVM-RL balance the
# pole within 100 minibatches (C-4.6-rvm-balances, the figure's main learning claim). The text
# reports no RV count for this figure: the RVs are shown, and no value is calibrated on them.
# Neural fitted Q and GPTD run at their published settings on the same seeds.
defaults:
  - override /experiment: fig_4_6

study:
  name: fig_4_6_gamma
  version: 1
  parameters: [fa.gamma]
  claims: [C-4.6-rvm-balances]
  # the target FA's bases at the end (the count fig-4.3's study calibrates on)
  diagnostic: {metric: n_rv, arm: rvm}
  baselines: [nn, gptd]

hydra:
  sweeper:
    params:
      arm: fig_4_6/rvm
      seed: range(100,105)
      reading: primary
      fa.gamma: 0.1,0.316,1.0,3.16,10.0
