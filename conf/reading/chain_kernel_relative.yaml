# @package _global_
# The kernel width on the chain (fig-3.3). Chapter 3 gives no width and no input
# normalisation ("we use Gaussian kernel to localize the state or state-action space"; only
# chapter 4 states "the RBF kernel with normalized input"). Primary: a width fixed in states,
# the same at every chain size (gamma_k = 30 on inputs scaled as on the 21-state chain,
# fa.bounds [[0, -1], [20, 1]]: neighbouring states k = 0.41) -- the text's explanation for
# 100 states, "not all states are explored so it oscillates when it starts from unexplored
# region", presumes a kernel local in states. This reading: a width relative to the chain
# (inputs standardised by each chain's own bounds: neighbouring states k = 0.965 at 101).
reading: chain_kernel_relative
reading_when: {env.id: sbrl/Chain-v0}
reading_sets: {fa.bounds: null}
