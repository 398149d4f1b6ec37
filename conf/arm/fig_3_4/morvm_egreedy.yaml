# @package _global_
# moRVM-RL (l = 10) with epsilon-greedy, epsilon 1 -> 0.1 exponentially over the run
# (section 3.3). One boRVM per action on the state (x, v) (eq. 3.1); only the output of the
# action taken learns from a sample, with its own beta (section 3.2).
# Kernel: RBF on (x, v) standardised by the env's bounds [-5, 5] x [-10, 10], gamma_k = 1,
# the same for GPTD (gptd.yaml): the broadest width tried and the cheapest. beta from the
# stored samples only (fa.beta_memory = 0, the morvm_rl default; OnlineRVM docstring).
# Pilots, epsilon 1 -> 0.1 over 500 episodes: seed 0, greedy 0.88 of the reference
# controller's reward at episode 180; seed 1, greedy 0.95 at episode 300, then every output's
# beta falls below 0.01 and the greedy reward to 0.01 by episode 400. With beta pooled over
# every forgotten residual (fa.beta_memory = null) the outputs lost all their RVs (seed 0,
# 200 episodes); with a 10-sample memory (fa.beta_memory = 10), 0.94 at episode 180, 0.03 at
# 200. Earlier pilot (beta_memory = null, 40 episodes): no width in 1, 3, 10, 30 kept its RVs.
# GPTD learns at every width tried (1, 3, 10: greedy 95-98% of the reference after 40
# episodes, 54 / 105 / 224 bases).
defaults:
  - override /fa: morvm_rl
  - override /exploration: epsilon_greedy
arm: morvm_egreedy
fa:
  gamma: 1.0
  buffer_size: 10
exploration:
  start: 1.0
  end: 0.1
