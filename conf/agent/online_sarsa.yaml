# Online RVM-RL, Algorithm 1 (section 3.2; sbrl.agents.online_sarsa): at every step the TD
# target y = r + discount * Q(s', a') (rule: sarsa; q_learning uses max_a Q(s', a)), the RV
# targets refreshed to the current estimates (refresh_targets), then one partial_fit of the
# online RVM. Episodes of steps_per_episode steps from a fresh reset; the exploration
# parameter decays once per episode. kind: gptd runs the online GPTD baseline (GPSARSA,
# sbrl.agents.gptd) on the same schedule. Greedy evaluation every eval_every episodes.
# Schema: sbrl.config.OnlineSARSAConf.
defaults:
  - online_sarsa_schema
  - _self_
kind: online_sarsa
discount: 0.99
n_episodes: 500
steps_per_episode: 500
rule: sarsa
refresh_targets: true
eval_every: 10
