# @package _global_
# Near-duplicate guard of the online RVMs (chapter 3). The text is silent: no sentence
# treats a candidate whose design column nearly repeats a stored one. Primary: the fast algorithm's reference
# implementation (SparseBayes) refuses a candidate whose column cosine with a stored basis
# exceeds 1 - 1e-3 (fa.max_cosine 0.999). This reading: a looser guard, 1 - 1e-2 (0.99), which
# also refuses neighbouring chain states (cosine 0.994) as near-collinear pairs.
reading: guard_loose
reading_when: {}
reading_sets: {fa.max_cosine: 0.99}
