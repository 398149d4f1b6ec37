# @package _global_
# The RVM-RL agent with RV sampling (eq. 5.2) that fig-5.5 trained (its arm rv_sampling).
arm: rv_sampling
