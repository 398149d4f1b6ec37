# @package _global_
# The noise precision beta of online RVM-RL (chapter 3). Section 3.1 manages Phi as the
# kernel matrix of the stored samples (RVs and buffer) and re-estimates beta by eq. 2.14,
# beta = (N - sum_i gamma_i) / ||t - Phi mu||^2. Primary: N and the residuals are those of the
# stored samples (fa.beta_memory 0). This reading: beta pooled over the residuals of every
# sample seen, the forgotten ones included (fa.beta_memory null; sbrl.fa.OnlineRVM).
reading: beta_pooled
reading_when: {}
reading_sets: {fa.beta_memory: null}
