"""What the sine-curve figures (fig-3.1, fig-6.2) share: their data from the config."""

from __future__ import annotations

import numpy as np
from omegaconf import DictConfig

from sbrl.datasets import curve_grid, curve_samples
from sbrl.seeding import rng


def curve_data(cfg: DictConfig):
    """(X, T, X_grid, T_grid) of a job: noisy training samples and the true test curve."""
    d = cfg.data
    X, T = curve_samples(rng(cfg.seed, "data"), outputs=list(d.outputs), n_samples=d.n_samples,
                         noise_std=d.noise_std, low=d.low, high=d.high, spacing=d.spacing)
    X_grid, T_grid = curve_grid(list(d.outputs), d.n_test, d.low, d.high)
    return X, T, X_grid, T_grid


def rms(prediction: np.ndarray, truth: np.ndarray) -> float:
    """Root-mean-square error against the true (noise-free) curve, over all outputs."""
    prediction = np.asarray(prediction).reshape(truth.shape)
    return float(np.sqrt(np.mean((prediction - truth) ** 2)))
