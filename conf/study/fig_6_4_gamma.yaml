# @package _global_
# The width of the kernel of pole-balancing practice and of fRVM-RL after it, over the
# normalised inputs. The text gives gamma_k = 20 for this test (section 6.3.2) but not how the
# inputs were scaled; a grid over gamma_k (two decades, centred on the published 20) studies
# that scaling. It asks whether some scaling makes fRVM-RL reach the optimum more than 40
# minibatches before RVM-RL (C-6.4-faster, the figure's main learning claim) and whether one
# gives the text's basis: "In 30 practice stages, RVMs produced from 7 to 20 of RVs" (section
# 6.3.2); the count calibrated on is the practised basis, beside 11.8, the geometric middle of
# 7-20 (the rule compares in log ratio).
# RVM-RL, neural fitted Q and GPTD run at their published settings on the same seeds.
defaults:
  - override /experiment: fig_6_4

study:
  name: fig_6_4_gamma
  version: 1
  parameters: [fa.gamma]
  claims: [C-6.4-faster, C-6.4-baselines-fail]
  diagnostic: {metric: practice_n_basis, arm: frvm, text: 11.8}
  baselines: [rvm, nn, gptd]

hydra:
  sweeper:
    params:
      arm: fig_6_4/frvm
      seed: range(100,105)
      reading: primary
      fa.gamma: 2.0,6.32,20.0,63.2,200.0
