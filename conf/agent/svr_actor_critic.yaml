# The actor-critic online-SVR agent (Lee, Kim & Lee 2010, ref. [62], as we read it): an
# accurate online SVR critic V(s) regressing TD targets r + gamma V(s'), an online SVR actor
# p(s, a) regressing p + beta delta, Gibbs softmax over p (the exploration group's
# temperature). Each SVR keeps the max_samples most recent samples. The run is cut into
# minibatch-sized chunks only to evaluate it on the fig-4.3 schedule.
# sbrl.agents.svr_actor_critic; schema sbrl.config.SVRActorCriticConf.
defaults:
  - svr_actor_critic_schema
  - _self_
discount: 0.99
n_minibatches: 200
samples_per_minibatch: 1000
actor_step: 0.5
max_samples: 300
critic: {C: 10.0, epsilon: 0.05, gamma: 1.0}
actor: {C: 1.0, epsilon: 0.1, gamma: 1.0}
