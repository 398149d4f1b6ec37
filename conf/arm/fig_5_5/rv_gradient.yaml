# @package _global_
# §5.4's proposal: "combine Equation (5.1) and Equation (5.2) by using the RV actions as starting
# position for gradient search". The RVM of rv_sampling; SCG ascent of Q(s, .) from each of at
# most 5 RV actions (the budget; all RV actions: agent.search_max_starts=null).
defaults:
  - override /fa: rvm
arm: rv_gradient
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
  search: rv_gradient
  search_iterations: 20
  search_max_starts: 5
