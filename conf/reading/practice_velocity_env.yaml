# @package _global_
# The velocity range of mountain car's random practice (fig-6.3): "we randomly generate samples
# p = (x_t, xdot_t) in the range of x_t in [-1.2, 0.5] and xdot_t in [-2.0, 2.0]", while the
# task's velocity stays within +-0.07 ("revisiting the mountain car problem in Chapter 4", the
# classic dynamics). Primary: the range as stated (agent.practice.state_low [-1.2, -2.0],
# state_high [0.5, 2.0]); the env is put into each sampled state and stepped, which clips the
# velocity to +-0.07. The text presents random sampling as practice "without knowing the
# dynamics of the world", so a box wider than the reachable states is what it describes, and
# both bounds are written out. This reading: the env's own velocity bounds, xdot in
# [-0.07, 0.07] (the ranges the chapter-4 kernel normalises by), with the text's x range.
reading: practice_velocity_env
reading_when: {env.id: sbrl/MountainCar-v0, agent.practice.mode: random}
reading_sets: {agent.practice.state_low: [-1.2, -0.07], agent.practice.state_high: [0.5, 0.07]}
