# @package _global_
# Whose Q the Bellman target takes (Algorithm 2): "Set target y = r_t + gamma max_a
# Q_{w,alpha,beta}(s_{t+1}, a)". Primary: the target FA, which "shapes the target function
# approximator for the next Q value estimation" (section 4.1; agent.bellman_target fa). This
# reading: the subscripts name a trained RVM, the last one the filter accepted
# (agent.bellman_target last_rvm); the agent still acts with the target FA.
reading: target_last_rvm
reading_when: {agent.blend: union}
reading_sets: {agent.bellman_target: last_rvm}
