# @package _global_
# Online GPTD as fig-4.3's arm (conf/arm/fig_4_3/gptd.yaml): gamma_k = 0.01, nu = 0.1,
# eta = 1e-4, sigma0 = 0.1 (section 6.3.1 repeats them), this figure's discount.
defaults:
  - /arm/fig_4_3@_global_: gptd
arm: gptd
