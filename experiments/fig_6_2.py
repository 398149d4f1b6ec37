"""The fixed-basis RVM with seven preset RVs on the sine curve (Figure 6.2, section 6.2.1).

The fRVM keeps its bases fixed and re-estimates only α, β, μ and Σ (eq. 2.11, 2.14). The
dissertation presets seven RVs "manually" without listing them; we space them evenly over
[-9, 9]. The full RVM with the same kernel (γk = 0.06) is the yardstick of
C-6.2-fixed-fit: "comparable" is read as a mean RMS error (over runs) at most 1.5× the full
RVM's (the claim's threshold in CATALOGUE.md, on the ratio of the two means).
"""

from __future__ import annotations

import logging

import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig

from experiments._curves import curve_data, rms

log = logging.getLogger(__name__)

CLAIMS = ("C-6.2-fixed-fit",)


def run(cfg: DictConfig, run) -> None:
    X, T, X_grid, T_grid = curve_data(cfg)
    fa = instantiate(cfg.fa).fit(X, T[:, 0])
    mean, std = fa.predict(X_grid, return_std=True)
    error = rms(mean, T_grid)
    n_rv = len(fa.relevance_vectors_)
    run.log_metrics(0, {"final_rms": error, "final_n_rv": n_rv, "n_iter": fa.n_iter_,
                        "beta": fa.beta_, "noise_std_estimate": 1.0 / np.sqrt(fa.beta_)})
    log.info("%s seed=%d: %d bases, RMS %.4f, %d iterations", cfg.arm, cfg.seed, n_rv, error, fa.n_iter_)
    run.log_npz("fit", X=X, T=T, X_grid=X_grid, T_grid=T_grid, mean=mean, std=std,
                relevance_vectors=fa.relevance_vectors_, coef=fa.coef_)


def report(runs):
    import matplotlib.pyplot as plt
    import pandas as pd

    from sbrl.report import Claim, Evidence, Rendered

    arms = runs.arms
    # one panel per arm and one of the errors, two panels a row: readable at a page's width
    ncols = 2
    nrows = -(-(len(arms) + 1) // ncols)
    fig, grid = plt.subplots(nrows, ncols, figsize=(9.5, 3.8 * nrows), squeeze=False)
    axes = list(grid.flat)[:len(arms) + 1]
    for ax in list(grid.flat)[len(arms) + 1:]:
        ax.axis("off")
    rows = []
    for ax, arm in zip(axes, arms):
        first = runs.of_arm(arm).iloc[0]
        fit = runs.npz(first.run_id, "fit")
        x, xg = fit["X"][:, 0], fit["X_grid"][:, 0]
        ax.scatter(x, fit["T"][:, 0], s=8, color="tab:blue", alpha=0.7, label="training samples")
        ax.plot(xg, fit["T_grid"][:, 0], "k--", linewidth=0.8, label="true curve")
        ax.plot(xg, fit["mean"], color="tab:red", label="prediction")
        ax.fill_between(xg, fit["mean"] - 2 * fit["std"], fit["mean"] + 2 * fit["std"],
                        color="tab:red", alpha=0.15, linewidth=0, label="±2 predictive std")
        rv = fit["relevance_vectors"][:, 0]
        nearest = np.abs(xg[None, :] - rv[:, None]).argmin(axis=1)
        ax.scatter(rv, fit["mean"][nearest], s=50, color="tab:red", edgecolor="k", zorder=5,
                   label=f"RVs ({len(rv)})")
        ax.set_title(f"{arm} (seed {first.seed})")
        ax.set_xlabel("x")
        ax.legend(fontsize=7, loc="upper right")
    ax = axes[-1]
    for i, arm in enumerate(arms):
        errors = runs.of_arm(arm)["metrics.final_rms"].to_numpy()
        ax.scatter(np.full(len(errors), i) + np.linspace(-0.1, 0.1, len(errors)), errors, s=14)
        ax.errorbar([i], [errors.mean()], fmt="k_", markersize=25)
        rows += [{"arm": arm, "seed": s, "final_rms": e, "final_n_rv": n}
                 for s, e, n in zip(runs.of_arm(arm)["seed"], errors, runs.of_arm(arm)["metrics.final_n_rv"])]
    ax.set_xticks(range(len(arms)), arms)
    ax.set_ylabel("RMS error vs the true curve")
    ax.set_title("final error: one dot per run, bar = mean", fontsize=10)
    fig.suptitle(f"fig-6.2: fixed-basis RVM on the sine curve ({runs.profile}, {len(runs)} runs)")
    fig.tight_layout()
    data = pd.DataFrame(rows)

    if {"frvm", "rvm"} <= set(arms):
        f = data[data.arm == "frvm"]["final_rms"].to_numpy(float)  # per run: RMS error vs the true curve
        r = data[data.arm == "rvm"]["final_rms"].to_numpy(float)
        n_rvm = data[data.arm == "rvm"]["final_n_rv"].mean()
        # "we can obtain good predictions" with the bases fixed (§6.2.1, pp. 87-88): an fRVM error
        # comparable to the full RVM's, i.e. a ratio of the mean errors at most 1.5
        evidence = Evidence(statistic="mean over runs of the fRVM's RMS error vs the true curve / the full RVM's",
                            samples=(f, r), fn=lambda frvm, rvm: frvm.mean() / rvm.mean())
        claim = Claim("C-6.2-fixed-fit", "fRVM with 7 preset RVs fits close to the true curve",
                      f"RMS fRVM {f.mean():.4f} vs full RVM {r.mean():.4f} ({n_rvm:.1f} RVs); ratio "
                      f"{f.mean() / r.mean():.2f}", evidence=evidence,
                      note=f"runs whose fRVM error is below the full RVM's mean: {int((f < r.mean()).sum())} of "
                           f"{len(f)}")
    else:
        claim = Claim("C-6.2-fixed-fit", "fRVM with 7 preset RVs fits close to the true curve",
                      "needs the frvm and rvm arms")
    return Rendered(figure=fig, data=data, claims=[claim])
