# @package _global_
# The gptd agent trained by fig-4.3 (its final target FA).
arm: gptd
