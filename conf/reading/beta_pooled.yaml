# @package _global_
# The noise precision beta of online RVM-RL (chapter 3). The oRVM keeps "the kernel matrix"
# of its RVs, and for boRVM "Now, Phi includes the feature vector phi's for the candidate
# samples" (section 3.1.1); beta is re-estimated by eq. 2.14, beta = (N - sum_i gamma_i) /
# ||t - Phi mu||^2. Primary: N and the residuals are those of the samples in Phi, the stored
# ones (fa.beta_memory 0). This reading: beta pooled over the residuals of every
# sample seen, the forgotten ones included (fa.beta_memory null; sbrl.fa.OnlineRVM).
reading: beta_pooled
reading_when: {}
reading_sets: {fa.beta_memory: null}
