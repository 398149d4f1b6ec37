# @package _global_
# The primary reading: every ambiguous sentence read as each figure's report argues from the
# text (the defaults of the configs). Each other file of conf/reading/ changes one of them.
reading: primary
reading_when: {}
reading_sets: {}
