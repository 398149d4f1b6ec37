# @package _global_
# Figure 3.1: oRVM, boRVM and moRVM fitting the sine curve online, samples fed left to right.
# Arms: conf/arm/fig_3_1/. Claims: C-3.1-rv-order, C-3.1-buffer-accuracy.
defaults:
  - override /data: curve
  - override /arm: fig_3_1/borvm

figure: fig-3.1
module: experiments.fig_3_1
caption: >-
  Figure 3.1: oRVM, boRVM (l = 25) and moRVM on the sine curve. 100 noisy samples of
  sinc(x) = sin(x)/x on [-10, 10] (noise std 0.1) are fed left to right, one at a time;
  run-time estimates every few samples and the final fit. Paper: 8, 24 and 41 RVs.

scales:
  paper: {runs: 10, n_samples: 100, snapshot_every: 10}
  smoke: {runs: 2, n_samples: 30, snapshot_every: 10}
scale: ${scales.${profile}}

data:
  n_samples: ${scale.n_samples}

hydra:
  sweeper:
    params:
      arm: fig_3_1/orvm,fig_3_1/borvm,fig_3_1/morvm
      seed: range(${scale.runs})
      # the readings that can change this figure's claims (conf/reading/; primary first)
      reading: primary,guard_loose,iterations_1000
