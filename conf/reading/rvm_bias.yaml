# @package _global_
# The bias of chapter 5's RVM. Section 5.1.2 writes the RVM's mean estimate with a bias,
# "Q = f(x) = sum_n w_n k(x, x_n) + b", while section 5.3 describes the first episodes as "This
# pure exploration stage does not have any success record, but it accumulates the RV samples
# with continuous actions": before any success every Bellman target is the same constant, which
# an RVM with a bias fits with the bias alone, keeping no RV (nothing for RV sampling to
# revisit; a uniformly random arm does not touch the goal in 1000 steps: 0 of 20 episodes).
# Primary: no bias (fa.bias false in the RVM arms of fig-5.5), the reading under which the
# described stage happens. This reading: the bias of section 5.1.2 (fa.bias true).
reading: rvm_bias
# Only for the RV-sampling arm: the C-5.5 claims judge it (the rv_gradient arm of section 5.4's
# proposal enters no claim, so this reading of it would cost 20 min of the sweep for nothing).
reading_when: {agent.kind: replay_rvm, agent.search: rv_sampling}
reading_sets: {fa.bias: true}
