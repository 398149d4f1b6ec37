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
reading: pilot_tuned
reading_cases:
  - when: {figure: fig-4.3, arm: rvm}
    sets: {fa.gamma: 0.316}
