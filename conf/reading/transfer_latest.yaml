# @package _global_
# What is transferred (Algorithm 2): "Store RV(RVM_{t+1}) for transfer"; "X_transfer are the
# accumulated snapshot samples to be used as an initial bases for next minibatch training".
# Primary: the accumulated store, every accepted RVM's RV samples (agent.transfer
# accumulated). This reading: the latest accepted RVM's RVs only (agent.transfer latest).
reading: transfer_latest
reading_when: {agent.transfer: accumulated}
reading_sets: {agent.transfer: latest}
