# @package _global_
# Near-duplicate guard of the online RVMs (chapter 3). The text is silent: no sentence
# treats a candidate whose design column nearly repeats a stored one. Primary: the fast
# algorithm's reference implementation (SparseBayes) refuses a candidate whose column cosine
# with a stored basis exceeds 1 - 1e-3 (fa.max_cosine 0.999). This reading: the looser
# tolerance 1 - 1e-2 (0.99), a guard that refuses more candidates, also near-collinear pairs
# such as neighbouring states of a long chain under a broad kernel (cosine 0.994).
reading: guard_loose
reading_when: {}
reading_sets: {fa.max_cosine: 0.99}
