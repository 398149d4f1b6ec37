# @package _global_
# Chapter 5's agent unchanged (§5.2, §5.3): one RVM, relevant experience replay, RV sampling
# (eq. 5.2), c = 0.6, at most 100 iterations, tolerance 1e-5, no bias basis (fig-5.5's primary
# reading: conf/arm/fig_5_5/rv_sampling.yaml gives the reason).
#
# The kernel: "depending on the selection of kernel parameters, it is likely to have more than
# one local maximum" (§5.2.2). gamma_k = 10, the one kernel width chapter 5 gives (§5.3), on
# [s, a] standardised by the chain's state bounds [0, N - 1] and the action box [-1, 1]
# (fa.bounds null: sbrl.kernels' x~ = (x - centre) sqrt(12) / (upper - lower)). On the default
# chain (N = 10, a move of 9a states) that is a kernel of exp(-10 (sqrt(12)/9)^2) = 0.23 between
# neighbouring states, exp(-10 (sqrt(3)/9)^2) = 0.69 between actions one move (1/9) apart, and
# exp(-30) between the two ends' optimal jumps from one state (1 apart in a): local enough for
# a bump of Q per RV, so Q(s, .) can have as many local maxima as it has RVs near s, and the two
# modes of the true Q* stay apart. The product kernel k_s k_a of §5.2.3 with one gamma_k on both
# factors is this RBF on [s, a] (conf/arm/fig_5_5/rv_sampling.yaml).
defaults:
  - override /fa: rvm
arm: rv_sampling
fa:
  gamma: 10.0
  max_iter: 100
  tol: 1.0e-5
  bias: false
agent:
  search: rv_sampling
