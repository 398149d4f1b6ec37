# Noisy samples of Tipping's sinc on [-10, 10] (sbrl.datasets). Schema: CurveDataConf.
defaults:
  - curve_schema
  - _self_
outputs: [sinc]
n_samples: 100
noise_std: 0.1
low: -10.0
high: 10.0
spacing: even    # Tipping's equally spaced inputs, fed left to right
n_test: 1000     # the evaluation grid for the error against the true curve
