# @package _global_
# The width of the kernel of mountain-car practice and of fRVM-RL after it, over the
# normalised inputs. The text gives gamma_k = 1.0 and "The RBF kernel parameter gamma_k is not
# changed" between practice and RL (section 6.3.1), but not how the inputs were scaled; a
# grid over gamma_k (two decades, centred on the published 1.0) studies that scaling. It asks
# whether some scaling makes fRVM-RL converge about 100 minibatches before RVM-RL
# (C-6.3-faster, the figure's main learning claim) and whether one gives the text's small
# basis: 10 practices "result in different numbers of RVs, ranging from 12 to 18"
# (C-6.3-practice-rvs); the count calibrated on is the practised basis, beside 14.7, the
# geometric middle of 12-18 (the rule compares in log ratio).
# RVM-RL, neural fitted Q and GPTD run at their published settings on the same seeds.
defaults:
  - override /experiment: fig_6_3

study:
  name: fig_6_3_gamma
  version: 1
  parameters: [fa.gamma]
  claims: [C-6.3-faster, C-6.3-practice-rvs, C-6.3-no-jumpstart]
  diagnostic: {metric: practice_n_basis, arm: frvm, text: 14.7}
  baselines: [rvm, nn, gptd]

hydra:
  sweeper:
    params:
      arm: fig_6_3/frvm
      seed: range(100,105)
      reading: primary
      fa.gamma: 0.1,0.316,1.0,3.16,10.0
