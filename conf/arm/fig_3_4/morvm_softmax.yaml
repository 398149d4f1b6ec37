# @package _global_
# moRVM-RL (l = 10) with softmax selection, temperature 3 -> 0.005 exponentially over the
# run (section 3.3). FA as morvm_egreedy.yaml (gamma_k = 1, l = 10, fa.beta_memory = 0; pilot
# there). Pilots over 500 episodes: seed 0, greedy 0.76 of the reference at episode 200;
# seed 1, at most 0.02 except 0.68 at episode 450.
defaults:
  - override /fa: morvm_rl
  - override /exploration: softmax
arm: morvm_softmax
fa:
  gamma: 1.0
  buffer_size: 10
exploration:
  start: 3.0
  end: 0.005
