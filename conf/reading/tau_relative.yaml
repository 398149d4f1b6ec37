# @package _global_
# The RMSE filter's threshold (Algorithm 2): "if RMSE < tau then ..."; "When the training RMSE
# is greater than a preset threshold, we ignore the current RVM". tau is not given. Primary: an
# absolute threshold in reward units (agent.filter rmse; the arms' tau). This reading: a
# scale-free threshold, RMSE < 0.5 std(y) of the fit's own Bellman targets (the fit explains
# at least 75% of their variance), which does not tighten as the Q values grow.
reading: tau_relative
reading_when: {agent.filter: rmse}
reading_sets: {agent.filter: rmse_relative, agent.filter_threshold: 0.5}
