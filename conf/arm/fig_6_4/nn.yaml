# @package _global_
# Neural fitted Q as fig-4.6's arm (conf/arm/fig_4_6/nn.yaml): two tanh layers of 10, 80 SCG
# iterations per minibatch, warm-started (section 6.3.2 repeats them), for 100 minibatches.
defaults:
  - /arm/fig_4_6@_global_: nn
arm: nn
agent:
  n_minibatches: ${scale.n_minibatches}
