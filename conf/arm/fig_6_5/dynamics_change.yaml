# @package _global_
# Figure 6.5 (c) dynamic sampling, state-change prediction: 100 consecutive random-action steps from the env's start distribution, targets s' - s (conf/practice/dynamics_change.yaml; fig-6.4's practice);
# then fRVM-RL as fig-6.4's arm (conf/arm/fig_6_4/frvm.yaml: c = 0.2, fRVM at most 10
# iterations) with the swept gamma_k for practice and fRVM-RL alike. The arm's name carries
# gamma_k, so each (practice option, gamma_k) is its own arm of the report.
defaults:
  - /arm/fig_6_4@_global_: frvm
  - override /practice: dynamics_change
arm: dynamics_change_g${fa.gamma}
