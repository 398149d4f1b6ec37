# @package _global_
# Iterations per online update (chapter 3). Chapter 3 gives no bound on the RVM iterations
# run for each new sample. Primary: chapters 4-6's "For each RVM training, the maximum number
# of iterations was set to 100" (fa.max_iter 100). This reading: iterate to convergence,
# bounded at 1000 iterations per sample.
reading: iterations_1000
reading_when: {}
reading_sets: {fa.max_iter: 1000}
