# Chapter 5's RVM-RL with one function approximator and relevant experience replay (§5.2.1,
# Figure 5.1) over continuous actions. sbrl.agents.replay_rvm; schema sbrl.config.ReplayRVMRLConf.
defaults:
  - replay_rvm_schema
  - _self_
discount: 0.99           # not given in chapter 5; chapters 3-4 use 0.99
n_episodes: 200
max_episode_steps: null  # the env's registered limit (1000 for the octopus arm)
batch: episode           # one fit per episode ("The episodes are repeated 200 times")
search: rv_sampling      # eq. 5.2
search_start: best_rv
search_iterations: 20
search_max_starts: null
# No RMSE filter: chapter 5 lists every parameter of its runs (gamma_k, c, iterations, tolerance)
# and no threshold; its framework keeps "an additional weight update rule and the novel
# relevant experience replay" (chapter 5, introduction).
filter: accept_all
filter_threshold: 1.0
blend: union             # the one RVM: w <- (1 - c) w + c w_new over the new fit's RVs
blend_c: 0.6             # "the learning rate c = 0.6" (§5.3)
blend_discarded: zero    # the one RVM keeps the new fit's RVs ("21 RVs are achieved", §5.3)
transfer: latest         # the snapshot memory: the current RVs' samples, replayed with the next batch
replay_as_initial_basis: false
warm_start: false
transfer_tasks: null     # fig-5.7: goals of the single-goal tasks whose final RVs start the run
task_episodes: null      # episodes of each such task (null: n_episodes)
