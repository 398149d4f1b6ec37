# @package _global_
# fRVM-RL after practice (Algorithm 3, section 6.3.1): practice on 1000 random states, x in
# [-1.2, 0.5], xdot in [-2.0, 2.0] as the text states (reading practice_velocity_env: the env's
# own velocity bounds +-0.07), state-change targets, gamma_k = 1.0, at most 100 iterations;
# then fRVM-RL on the practised basis, gamma_k kept at 1.0, c = 0.2, fRVM at most 10 iterations.
defaults:
  - override /agent: frvm_rl
  - override /fa: frvm
  - override /practice: random
arm: frvm
fa:
  gamma: 1.0
  max_iter: 10
  tol: 1.0e-5
agent:
  blend_c: 0.2
  practice:
    n_samples: ${scale.practice_samples}
    state_low: [-1.2, -2.0]
    state_high: [0.5, 2.0]
