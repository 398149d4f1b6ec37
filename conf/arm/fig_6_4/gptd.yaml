# @package _global_
# Online GPTD as fig-4.6's arm (conf/arm/fig_4_6/gptd.yaml): nu = 1e-5, eta = 0.1, sigma0 = 10,
# gamma_k = 1e-5 (section 6.3.2 repeats them), for 100 minibatches.
defaults:
  - /arm/fig_4_6@_global_: gptd
arm: gptd
agent:
  n_minibatches: ${scale.n_minibatches}
