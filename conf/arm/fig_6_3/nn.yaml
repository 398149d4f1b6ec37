# @package _global_
# Neural fitted Q as fig-4.3's arm (conf/arm/fig_4_3/nn.yaml): two tanh layers of 20, 20 SCG
# iterations per minibatch, warm-started (section 6.3.1 repeats them), this figure's discount.
defaults:
  - /arm/fig_4_3@_global_: nn
arm: nn
