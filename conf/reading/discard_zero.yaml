# @package _global_
# The FA's RVs that a new RVM does not keep (Algorithm 2, c < 1): "RV(FA) = RV(FA) U
# RV(RVM_{t+1}), w(FA) = (1 - c) w(FA) + c w(RVM_{t+1}) ... The weights for discarded RVs become
# zero. In this approach, the increment of the RVs can lead to an very large number of them."
# Primary: a discarded RV's weight in the new RVM is zero, so the blend fades it by (1 - c)
# per accepted minibatch and the union grows (agent.blend_discarded fade). This reading: its
# weight in the FA is set to zero, so the FA keeps the new RVM's RVs only
# (agent.blend_discarded zero). With c = 1 the two readings coincide.
reading: discard_zero
reading_when: {agent.blend: union}
reading_sets: {agent.blend_discarded: zero}
