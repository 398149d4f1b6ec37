# fRVM-RL (Algorithm 3): the minibatch fitted-Q agent with a fixed-basis RVM on the practised
# basis; w <- (1 - c) w_t + c w_{t+1} per minibatch, no filter, no transfer, no basis added or
# removed. The practice stage is the practice group (conf/practice/, at agent.practice).
# sbrl.agents.frvm_rl; schema sbrl.config.FRVMRLConf.
defaults:
  - frvm_rl_schema
  - _self_
discount: 0.99
n_minibatches: 200
samples_per_minibatch: 1000
filter: accept_all
blend: union
blend_c: 0.2
transfer: none
