# @package _global_
# The RVM-RL agent trained by fig-4.6.
arm: rvm
