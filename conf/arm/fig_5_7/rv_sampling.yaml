# @package _global_
# fig-5.7's agent is fig-5.5's RV-sampling agent unchanged ("we used the same parameters that we
# used for the previous single goal experiment", §5.3): one RVM, relevant experience replay,
# RV sampling (eq. 5.2), gamma_k = 10, c = 0.6, 100 iterations, tolerance 1e-5, no bias.
defaults:
  - /arm/fig_5_5/rv_sampling
  - _self_
arm: rv_sampling
