# @package _global_
# fRVM with seven preset bases. The dissertation sets them "manually" without listing them;
# we space them evenly over [-9, 9] (our choice).
defaults:
  - override /fa: frvm
arm: frvm
fa:
  gamma: 0.06
  tol: 1.0e-3
  basis: [[-9.0], [-6.0], [-3.0], [0.0], [3.0], [6.0], [9.0]]
