# @package _global_
# moRVM-RL (l = 10) with epsilon-greedy, epsilon 1 -> 0.1 exponentially over the run
# (section 3.3). One boRVM per action on the state (x, v) (eq. 3.1); only the output of the
# action taken learns from a sample, with its own beta (section 3.2).
# Kernel: RBF on (x, v) normalised by the env's bounds [-5, 5] x [-10, 10], gamma_k = 1, the
# same for GPTD (gptd.yaml). Pilot (seed 0, 40 episodes of 500 steps, epsilon 1 -> 0.1 over
# the 40): with the OnlineRVM's own beta no width tried made moRVM-RL learn -- epsilon-greedy
# ends with 0 RVs at gamma_k = 1, 3, 10, 30 (13 RVs at 100) and earns <= 0.07 reward per
# step in the last 8 episodes (the reference controller: 0.98); softmax at gamma_k = 1
# reaches 0.43 in episodes 9-16, then falls back to 0.02.
# GPTD learns at every width tried (1, 3, 10: greedy 95-98% of the reference, 54 / 105 /
# 224 bases). gamma_k = 1 is kept for both FAs: the broadest tried (the dissertation's other
# RVM experiments use broad kernels, 0.1 and 0.01 on normalised inputs) and the cheapest.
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
