# @package _global_
# The dissertation's agent (§5.3): one RVM, relevant experience replay, RV sampling (eq. 5.2).
# gamma_k = 10, at most 100 iterations, tolerance 1e-5 (§5.3). The product kernel
# k_s(s, s') k_a(a, a') of §5.2.3 with the same gamma_k on both factors is the RBF on [s, a]
# (exp(-g|s~ - s~'|^2) exp(-g|a~ - a~'|^2) = exp(-g|x~ - x~'|^2)), so the RBF computes it;
# inputs standardised by the state bounds of the env and the action box [0, 1] (sbrl.kernels).
defaults:
  - override /fa: rvm
arm: rv_sampling
fa:
  gamma: 10.0
  max_iter: 100
  tol: 1.0e-5
  # No bias basis (the primary reading; reading rvm_bias adds it): "This pure exploration stage
  # does not have any success record, but it accumulates the RV samples" (§5.3). Before the
  # first success every target is the same -0.01 sum, which a bias fits with no kernel basis
  # at all (our pilot: 0 RVs in 12 episodes, so RV sampling never has an action to revisit);
  # only an RVM without one needs kernel bases, RVs with actions, to represent them.
  bias: false
agent:
  search: rv_sampling
