# @package _global_
# Where the octopus arm lies. Section 5.3: "Initially the base of the arm is placed close to
# (0, 0) and the arm is straight toward the right." The RL-Competition model the simulator
# follows puts the rest pose at U[i] = (i, 1), L[i] = (i, 0): its base midpoint (0, 0.5) is
# "close to (0, 0)", and the arm's axis, about which the physics is mirror-symmetric, is
# y = 0.5. Figure 5.7's goals (4, 2) and (4, -2) are then 1.5 and 2.5 from that axis, not
# alike; an arm centred on y = 0 sees them as mirror images.
# Primary: the competition's pose (env.kwargs.axis_y left at 0.5), the model the text cites.
# This reading: the arm centred on y = 0 (axis_y 0: U[i] = (i, 1/2), L[i] = (i, -1/2)), the
# base midpoint at (0, 0) exactly.
reading: arm_centred
# Only for the RV-sampling arms (fig-5.5's and fig-5.7's): the claims under this reading are
# theirs; the gradient arms enter no claim that the pose could move.
reading_when: {agent.kind: replay_rvm, agent.search: rv_sampling}
reading_sets: {env.kwargs.axis_y: 0.0}
