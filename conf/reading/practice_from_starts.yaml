# @package _global_
# The pole's practice samples (fig-6.4): "For the practice stage in the pole balancing
# environment, we use dynamic simulation and train an RVM to predict state changes. 100
# practice samples are good enough" ("100 samples (10 % of the number of steps in one
# minibatch)", the caption). Primary: the samples are consecutive steps of a random-action
# episode from the env's start distribution, as a minibatch collects its 1000 steps
# (agent.practice.episode_steps null: the env's 1000-step limit, so one 100-step stretch, in
# which the full-swing pole falls and turns over). This reading: every sample is one step from
# a fresh start state (episode_steps 1), the dynamics near upright only, the region a
# balancing policy visits; it gives 6-12 bases at gamma_k = 20 (the text: 7-20 RVs over 30
# practices) where the primary gives 68-85.
reading: practice_from_starts
reading_when: {env.id: sbrl/PoleBalancing-v0, agent.practice.mode: dynamics}
reading_sets: {agent.practice.episode_steps: 1}
