# @package _global_
# The comparison of §5.3 ("comparable to our previous continuous action search with neural
# networks [57]"): a tanh network on [s, a] (20-20, chapter 4's size; ref. [57]'s is not given),
# trained in place by SCG on each episode's Bellman targets; greedy action by SCG on dQ/da
# (back-propagation to the action input, §5.1.1) from the previous action, 20 iterations.
# No RVs, so nothing to replay: the network is the one FA (blend replace, transfer none).
defaults:
  - override /fa: nn
arm: nn_gradient
fa:
  hidden: [20, 20]
  scg_iterations: 20
agent:
  search: gradient
  search_start: previous
  search_iterations: 20
  blend: replace
  transfer: none
  warm_start: true
