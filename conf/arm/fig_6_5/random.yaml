# @package _global_
# Figure 6.5 (a) random sampling: 100 states uniform in the pole's state bounds (x in [-2.4, 2.4], xdot in [-6, 6], theta in [0, 2pi), thetadot in [-12, 12]), a uniformly random action each, state-change targets (conf/practice/random.yaml);
# then fRVM-RL as fig-6.4's arm (conf/arm/fig_6_4/frvm.yaml: c = 0.2, fRVM at most 10
# iterations) with the swept gamma_k for practice and fRVM-RL alike. The arm's name carries
# gamma_k, so each (practice option, gamma_k) is its own arm of the report.
defaults:
  - /arm/fig_6_4@_global_: frvm
  - override /practice: random
arm: random_g${fa.gamma}
