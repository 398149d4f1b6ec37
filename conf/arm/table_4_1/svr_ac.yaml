# @package _global_
# Actor-critic SVR-RL (ref. [62]). The dissertation gives none of its parameters ("chosen
# from pilot tests"); ours, from our pilots on mountain car (sbrl.agents.svr_actor_critic):
# RBF gamma_k = 1 on normalised inputs (standardised by the bounds, sbrl.kernels; about 12
# on inputs mapped to [0, 1]) for both SVRs, the state for the critic and the state-action
# pair for the actor; critic C = 10, epsilon = 0.05 (well below the ~0.4 per-step change of
# V along a path: a tube that wide lets a constant V satisfy TD); actor C = 1,
# epsilon = 0.1, beta = 0.5; a 300-sample window per SVR.
defaults:
  - override /agent: svr_actor_critic
arm: svr_ac
agent:
  actor_step: 0.5
  max_samples: 300
  critic: {C: 10.0, epsilon: 0.05, gamma: 1.0}
  actor: {C: 1.0, epsilon: 0.1, gamma: 1.0}
