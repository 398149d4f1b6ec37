# @package _global_
# Figure 6.2: the fixed-basis RVM (fRVM) with seven preset RVs on the sine curve,
# gamma_k = 0.06, tolerance 1e-3; a full RVM with the same kernel is the yardstick of
# C-6.2-fixed-fit. Arms: conf/arm/fig_6_2/.
defaults:
  - override /data: curve
  - override /arm: fig_6_2/frvm

figure: fig-6.2
module: experiments.fig_6_2
caption: >-
  Figure 6.2: fRVM with seven preset RVs on the sine curve (gamma_k = 0.06, tolerance 1e-3),
  beside a full RVM with the same kernel. 100 noisy samples of sinc(x) on [-10, 10].

scales:
  paper: {runs: 10, n_samples: 100}
  smoke: {runs: 2, n_samples: 40}
scale: ${scales.${profile}}

data:
  n_samples: ${scale.n_samples}

hydra:
  sweeper:
    params:
      arm: fig_6_2/frvm,fig_6_2/rvm
      seed: range(${scale.runs})
