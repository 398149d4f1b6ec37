# @package _global_
# The width of the one RVM's kernel over the octopus arm's standardised (state, action) inputs.
# The text gives gamma_k = 10 (section 5.3) but not how the 82 state variables and 32 muscle
# activations were scaled; scaling the standardised inputs by s multiplies gamma_k by s^2, so
# this grid over gamma_k studies the unreported scaling. With gamma_k = 10 on sbrl's inputs the
# kernel between two consecutive states is about 1e-8 (the velocities dominate): every fit
# stops at the iteration cap with 100 RVs and the RVM is a look-up table. So the grid reaches
# two decades wider (0.1) and one narrower (100): a narrower kernel can only make the table
# finer. It asks whether some scaling makes the learned arm reach the goal
# (C-5.5-reaches-goal, the figure's main learning claim) and whether one gives the text's
# sparsity: "After training, 21 RVs are achieved" (section 5.3). The velocity bound of the standardisation (ours,
# not the text's) is the other unreported scale, not studied here. Three pilot seeds, not
# five: a run at the wide end takes about 5.5 min (2026-12-25), so 7 values x 5 seeds would
# take over an hour on 2 cores; fewer seeds keep every value of the grid.
defaults:
  - override /experiment: fig_5_5

study:
  name: fig_5_5_gamma
  version: 1
  parameters: [fa.gamma]
  claims: [C-5.5-reaches-goal, C-5.5-converges]
  diagnostic: {metric: n_rv, arm: rv_sampling, text: 21}

hydra:
  sweeper:
    params:
      arm: fig_5_5/rv_sampling
      seed: range(100,103)
      reading: primary
      fa.gamma: 0.1,0.316,1.0,3.16,10.0,31.6,100.0
