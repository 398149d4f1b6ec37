# @package _global_
# fRVM-RL after random practice on LunarLander-v3 (section 6.3.3; no parameter given, ours):
# practice on L = 1000 consecutive samples of random-action episodes from the env's start
# distribution (mostly crashes), state-change targets, one RVM per state dimension (8), gamma_k = 1,
# at most 100 iterations; then fRVM-RL on the union of their RVs, gamma_k = 1, c = 0.2, fRVM at most
# 10 iterations (fig-6.3's); 200 minibatches of 1000 samples (fig-6.3's). Greedy evaluation: 5 seeded resets,
# at most 1000 steps each.
defaults:
  - override /env: lunar_lander
  - override /agent: frvm_rl
  - override /fa: frvm
  - override /practice: dynamics_change
arm: lunar_lander
fa:
  gamma: 1.0
  max_iter: 10
  tol: 1.0e-5
agent:
  blend_c: 0.2
  n_minibatches: ${scale.ll_minibatches}
  samples_per_minibatch: ${scale.ll_samples}
  practice:
    n_samples: ${scale.ll_practice}
exploration:
  steps: ${scale.ll_decay}
evaluation:
  n_start_states: ${scale.ll_starts}
  max_steps: ${scale.ll_max_steps}
