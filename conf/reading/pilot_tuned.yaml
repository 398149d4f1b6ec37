# @package _global_
# The settings the text leaves open, chosen as the text chose its own: "The following parameters
# are selected from pilot testing" and "gamma_k = 1.0 was the best from our pilot tests"
# (section 4.2.2, pole balancing). Primary: the published setting, read on sbrl's standardised
# inputs. This reading: for each study (conf/study/), the grid value whose runs on the pilot
# seeds (100 and up, never a verdict's 0-9) score best on the study's deciding claim, its first
# claim (the figure's main learning claim): furthest to the claim's side of its threshold.
#
# Written by `python -m sbrl.report.studies --derive` from the committed
# pilot results; do not edit by hand (tests/test_selection.py checks it is current).
# Study fig_4_3_gamma (v1, reports/studies/fig_4_3_gamma/sensitivity.csv): fa.gamma over 0.01,
# 0.0316, 0.1, 0.316, 1.0 on seeds 100-104; C-4.3-rvm-fewest-steps statistic and mean final RVs
# per value: 0.01: -179, 7 RVs; 0.0316: -199, 25.8 RVs; 0.1: -180, 90.8 RVs; 0.316: 7.23, 140
# RVs; 1.0: -11.9, 154 RVs. Rule: the best C-4.3-rvm-fewest-steps statistic over the grid (> 0
# holds). Chosen: fa.gamma = 0.316 (7.23 [-13.4, 33.7] on seeds 100-104).
# Study fig_4_6_gamma (v1, reports/studies/fig_4_6_gamma/sensitivity.csv): fa.gamma over 0.1,
# 0.316, 1.0, 3.16, 10.0 on seeds 100-104; C-4.6-rvm-balances statistic and mean final RVs per
# value: 0.1: 0.358, 196 RVs; 0.316: 0.365, 320 RVs; 1.0: 0.457, 375 RVs; 3.16: 0.358, 630 RVs;
# 10.0: 0.323, 994 RVs. Rule: the best C-4.6-rvm-balances statistic over the grid (>= 0.9
# holds). Chosen: fa.gamma = 1.0 (0.457 [0.372, 0.527] on seeds 100-104).
# Study fig_6_2_gamma (v1, reports/studies/fig_6_2_gamma/sensitivity.csv): fa.gamma over 0.006,
# 0.02, 0.06, 0.2, 0.6 on seeds 100-104; C-6.2-fixed-fit statistic and mean final RVs per value:
# 0.006: 2.08, 7 RVs; 0.02: 1.34, 6.6 RVs; 0.06: 0.88, 5.4 RVs; 0.2: 1.82, 6.4 RVs; 0.6: 3.85,
# 8.6 RVs. Rule: the best C-6.2-fixed-fit statistic over the grid (<= 1.5 holds). Chosen:
# fa.gamma = 0.06 (0.88 [0.678, 1.16] on seeds 100-104).
# Study fig_6_3_gamma (v1, reports/studies/fig_6_3_gamma/sensitivity.csv): fa.gamma over 0.1,
# 0.316, 1.0, 3.16, 10.0 on seeds 100-104; C-6.3-faster statistic and mean final RVs per value:
# 0.1: 15, 129 RVs; 0.316: 0, 169 RVs; 1.0: 0, 151 RVs; 3.16: 0, 157 RVs; 10.0: 0, 162 RVs.
# Rule: the best C-6.3-faster statistic over the grid (>= 50 holds). Chosen: fa.gamma = 0.1 (15
# [-51, 29] on seeds 100-104).
# Study fig_6_4_gamma (v1, reports/studies/fig_6_4_gamma/sensitivity.csv): fa.gamma over 2.0,
# 6.32, 20.0, 63.2, 200.0 on seeds 100-104; C-6.4-faster statistic and mean final RVs per value:
# 2.0: 0, 52.6 RVs; 6.32: 0, 63.6 RVs; 20.0: 0, 71.4 RVs; 63.2: 0, 82.4 RVs; 200.0: 0, 91.4 RVs.
# Rule: the best C-6.4-faster statistic over the grid (> 40 holds); 5 values tie, so the
# published one or the nearest to it. Chosen: fa.gamma = 20.0 (0 [0, 0] on seeds 100-104).
reading: pilot_tuned
reading_cases:
  - when: {figure: fig-4.3, arm: rvm}
    sets: {fa.gamma: 0.316}
  - when: {figure: fig-4.6, arm: rvm}
    sets: {fa.gamma: 1.0}
  - when: {figure: fig-6.2, arm: frvm}
    sets: {fa.gamma: 0.06}
  - when: {figure: fig-6.2, arm: rvm}
    sets: {fa.gamma: 0.06}
  - when: {figure: fig-6.3, arm: frvm}
    sets: {fa.gamma: 0.1}
  - when: {figure: fig-6.4, arm: frvm}
    sets: {fa.gamma: 20.0}
