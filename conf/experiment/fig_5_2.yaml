# @package _global_
# Figure 5.2: "Multi-modal Q function approximation with RVM-RL. As learning converges, relevance
# vectors are placed at the modes of Q function approximation" (§5.2.2): (a) Q plots, (b) Q values
# for all actions at "State 4". The text gives neither the problem nor any parameter; ours:
# the 10-state chain with one continuous jump a in [-1, 1] (sbrl/ContinuousChain-v0: the move is
# round(9a) states, goals at both ends paying 0.5 (left) and 1 (right), -1 per other step), whose
# optimal Q(s, .) has one maximum per end at every interior state; chapter 5's agent unchanged
# (conf/arm/fig_5_2/rv_sampling.yaml), gamma = 0.99 as in conf/agent/replay_rvm.yaml; epsilon
# 1 -> 0.01 exponentially per episode as in §5.3; 10 runs as every chapter-5 figure.
# Claim: C-5.2-rv-at-modes.
defaults:
  - override /env: continuous_chain
  - override /agent: replay_rvm
  - override /exploration: epsilon_greedy
  - override /arm: fig_5_2/rv_sampling

figure: fig-5.2
module: experiments.fig_5_2
caption: >-
  Figure 5.2: multi-modal Q function approximation with RVM-RL on a chain with one continuous
  jump: the learned Q over states and actions with its relevance vectors, beside the exact
  optimal Q, and Q for all actions at state 4.

scales:
  # 300 episodes: the chain has 8 interior start states and a landing move of width 1/18 of the
  # action range per end, so a uniformly random jump lands on a goal once in 9 steps; 300
  # episodes give each start state about 37 episodes, the last ~100 nearly greedy (epsilon
  # < 0.05).
  paper: {runs: 10, n_episodes: 300, max_steps: 50}
  smoke: {runs: 2, n_episodes: 6, max_steps: 10}
scale: ${scales.${profile}}

agent:
  discount: 0.99
  n_episodes: ${scale.n_episodes}
  max_episode_steps: ${scale.max_steps}
exploration:
  start: 1.0
  end: 0.01
  steps: ${scale.n_episodes}

hydra:
  sweeper:
    params:
      arm: fig_5_2/rv_sampling
      seed: range(${scale.runs})
