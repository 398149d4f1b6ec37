# @package _global_
# The width of RVM-RL's kernel over mountain car's normalised (state, action) inputs.
# The text gives gamma_k = 0.1 (section 4.2.1) but not how the inputs were scaled; scaling the
# normalised inputs by s is the same as multiplying gamma_k by s^2, so this grid over gamma_k
# (two decades, centred on the published 0.1) is the study of the unreported input scaling.
# It asks whether some scaling makes RVM-RL need the fewest steps (C-4.3-rvm-fewest-steps, the
# figure's main learning claim) and whether one gives the text's sparsity (Table 4.1: 11.5 RVs
# on average). Neural fitted Q and GPTD run at their published settings on the same seeds.
defaults:
  - override /experiment: fig_4_3

study:
  name: fig_4_3_gamma
  version: 1
  parameters: [fa.gamma]
  claims: [C-4.3-rvm-fewest-steps, C-4.3-nn-oscillates, C-4.3-gptd-stable-slower]
  # the target FA's bases at the end (what table-4.1 counts as ours) beside Table 4.1's mean
  diagnostic: {metric: n_rv, arm: rvm, text: 11.5}
  baselines: [nn, gptd]

hydra:
  sweeper:
    params:
      arm: fig_4_3/rvm
      seed: range(100,105)
      reading: primary
      fa.gamma: 0.01,0.0316,0.1,0.316,1.0
