# @package _global_
# The rvm agent trained by fig-4.3 (its final target FA).
arm: rvm
