# @package _global_
# The sparsity the text reports: "the mean and median of the number of RVs are 11.5 and 10.5"
# (Table 4.1, section 4.3). Primary: the published setting. This reading: for each study whose
# diagnostic carries the text's RV count, the grid value whose mean final RV count on the pilot
# seeds is nearest the text's, in log ratio; the count is the study's diagnostic metric (fitted
# Q's n_rv: the target FA's bases, the snapshot bases the text's Figure 4.8 plots; practice's
# practice_n_basis: the practised basis). Its sparsity claims are calibrated on the count, not
# evidence of it.
#
# Written by `python -m sbrl.report.studies --derive` from the committed
# pilot results; do not edit by hand (tests/test_selection.py checks it is current).
# Study fig_4_3_gamma (v1, reports/studies/fig_4_3_gamma/sensitivity.csv): fa.gamma over 0.01,
# 0.0316, 0.1, 0.316, 1.0 on seeds 100-104; C-4.3-rvm-fewest-steps statistic and mean final RVs
# per value: 0.01: -179, 7 RVs; 0.0316: -199, 25.8 RVs; 0.1: -180, 90.8 RVs; 0.316: 7.23, 140
# RVs; 1.0: -11.9, 154 RVs. Rule: the mean final RV count nearest the text's 11.5 (in log
# ratio). Chosen: fa.gamma = 0.01 (7 RVs on seeds 100-104).
# Study fig_6_3_gamma (v1, reports/studies/fig_6_3_gamma/sensitivity.csv): fa.gamma over 0.1,
# 0.316, 1.0, 3.16, 10.0 on seeds 100-104; C-6.3-faster statistic and mean final RVs per value:
# 0.1: 15, 129 RVs; 0.316: 0, 169 RVs; 1.0: 0, 151 RVs; 3.16: 0, 157 RVs; 10.0: 0, 162 RVs.
# Rule: the mean final RV count nearest the text's 14.7 (in log ratio). Chosen: fa.gamma = 0.1
# (129 RVs on seeds 100-104).
# Study fig_6_4_gamma (v1, reports/studies/fig_6_4_gamma/sensitivity.csv): fa.gamma over 2.0,
# 6.32, 20.0, 63.2, 200.0 on seeds 100-104; C-6.4-faster statistic and mean final RVs per value:
# 2.0: 0, 52.6 RVs; 6.32: 0, 63.6 RVs; 20.0: 0, 71.4 RVs; 63.2: 0, 82.4 RVs; 200.0: 0, 91.4 RVs.
# Rule: the mean final RV count nearest the text's 11.8 (in log ratio). Chosen: fa.gamma = 2.0
# (52.6 RVs on seeds 100-104).
reading: rv_calibrated
reading_cases:
  - when: {figure: fig-4.3, arm: rvm}
    sets: {fa.gamma: 0.01}
  - when: {figure: fig-6.3, arm: frvm}
    sets: {fa.gamma: 0.1}
  - when: {figure: fig-6.4, arm: frvm}
    sets: {fa.gamma: 2.0}
