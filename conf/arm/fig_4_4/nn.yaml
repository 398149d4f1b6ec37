# @package _global_
# The nn agent trained by fig-4.3 (its final target FA).
arm: nn
