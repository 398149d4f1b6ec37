# @package _global_
# Online GPTD (GPSARSA; Engel, Mannor & Meir) with accuracy threshold nu = 0.01 (section
# 3.3), on (x, v, a) standardised by the bounds, epsilon-greedy 1 -> 0.1 (the dissertation does
# not name GPTD's selection; the moRVM epsilon-greedy schedule is used). sigma0 = 0.1 as
# fig-4.3's GPTD. Kernel width gamma_k = 1, as the moRVM arms (pilot in morvm_egreedy.yaml).
defaults:
  - override /fa: gptd
  - override /exploration: epsilon_greedy
arm: gptd
agent:
  kind: gptd
fa:
  gamma: 1.0
  nu: 0.01
  sigma0: 0.1
  discount: ${agent.discount}
exploration:
  start: 1.0
  end: 0.1
