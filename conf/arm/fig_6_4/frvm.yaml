# @package _global_
# fRVM-RL after practice (Algorithm 3, section 6.3.2): practice on 100 samples of the
# dynamics (random-action episodes from the env's start distribution, near upright), state-
# change targets, gamma_k = 20, at most 100 iterations; then fRVM-RL on the practised basis,
# gamma_k = 20, c = 0.2, fRVM at most 10 iterations (the text gives 10 for mountain car only).
defaults:
  - override /agent: frvm_rl
  - override /fa: frvm
  - override /practice: dynamics_change
arm: frvm
fa:
  gamma: 20.0
  max_iter: 10
  tol: 1.0e-5
agent:
  blend_c: 0.2
  practice:
    n_samples: ${scale.practice_samples}
