"""oRVM, boRVM and moRVM fitting the sine curve online (Figure 3.1, section 3.1).

Samples of sinc(x) = sin(x)/x arrive left to right, one ``partial_fit`` at a time. After
each sample the job logs the error of the current estimate against the true curve and the
number of relevance vectors; every ``snapshot_every`` samples it keeps the run-time
estimate (the light red curves of the figure). The moRVM arm fits a 2-D output: sinc and a
damped cosine (our choice; the dissertation does not name its second output).
"""

from __future__ import annotations

import logging
import warnings

import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig
from sklearn.exceptions import ConvergenceWarning
from tqdm import tqdm

from experiments._curves import curve_data, rms
from sbrl.fa.online import unconverged_fits

log = logging.getLogger(__name__)

CLAIMS = ("C-3.1-rv-order", "C-3.1-buffer-accuracy")
ARMS = ("orvm", "borvm", "morvm")  # the figure's panels (a), (b), (c)
PAPER_RVS = {"orvm": 8, "borvm": 24, "morvm": 41}
#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = ("the 90 paper runs (3 arms × 10 seeds × 3 readings) of 2026-12-15 at commit 727c4a0, and 90 "
                    "runs of the primary reading with seeds 10-39; checked against their re-run into an empty store "
                    "on 2026-12-23 at commit 3538cd4, which gives every number quoted here (its per-step errors "
                    "within 7e-9 of theirs; the share of fits stopped by max_iter corrected on that day), and "
                    "their re-run into an empty store on 2026-12-24 at commits 84e3912 and edb3dee, whose "
                    "claims.csv and data.csv are those of 2026-12-23 byte for byte")
PAPER_NOTES_COMMITS = ("727c4a0", "3538cd4", "84e3912", "edb3dee")
PAPER_NOTES = """\
- **The order of the RV counts is too close to call; their size does not reproduce.** Our
  online RVMs end with 4.3 (oRVM), 4.8 (boRVM) and 12.5 (moRVM) RVs against the
  dissertation's 8, 24 and 41. boRVM keeps only 0.5 RVs more than oRVM on average, and the
  interval of that gap over the 10 seeds includes 0, so C-3.1-rv-order is inconclusive
  (the estimate asked for about 33 seeds). With 30 extra seeds (40 per arm) the gap is 0.45
  RVs [0, 0.9]: still not clear of 0; the two counts overlap (2-7 RVs each; boRVM keeps
  more in 21 of the 40 seeds, as many in 9, fewer in 10). moRVM's lead is clear.
- **Neither reading moves the counts**: a looser near-duplicate guard (4.2 / 4.8 / 12.1) or
  up to 1000 iterations per sample (4.3 / 5.0 / 12.2; under the primary reading the
  100-iteration bound stops 0%, 5% and 10% of the per-sample fits). Each update runs the
  fast marginal-likelihood algorithm on the stored samples, which prunes redundant bases;
  the dissertation's implementation evidently kept more of them, and its text does not say
  enough about its buffer rule and stopping criterion to tell which step differs.
- **boRVM fits better than oRVM under every reading** (RMS against the true curve 0.08 vs
  0.18 under the primary reading)."""


def relevance_vector_sets(fa) -> list:
    """The RV inputs of an online FA, one array per output (a single-output FA has one)."""
    rvs = fa.relevance_vectors_
    return list(rvs) if isinstance(rvs, (list, tuple)) else [rvs]


def run(cfg: DictConfig, run) -> None:
    X, T, X_grid, T_grid = curve_data(cfg)
    fa = instantiate(cfg.fa)
    multi_output = T.shape[1] > 1
    every = int(cfg.scale.snapshot_every)
    estimates, estimate_steps = [], []
    stopped = 0  # per-sample fits (of every output) that max_iter stopped so far
    # The dissertation caps each per-sample fit at 100 iterations: a fit the cap stops is
    # expected, and recorded per sample ("converged") instead of warned.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        for i in tqdm(range(len(X)), desc=f"{cfg.figure} {cfg.arm} seed={cfg.seed}", leave=False, disable=None):
            fa.partial_fit(X[i:i + 1], T[i:i + 1] if multi_output else T[i:i + 1, 0])
            prediction = np.asarray(fa.predict(X_grid)).reshape(T_grid.shape)
            n_rv = sum(len(r) for r in relevance_vector_sets(fa))
            converged = unconverged_fits(fa) == stopped  # 0: max_iter stopped this sample's fit
            stopped = unconverged_fits(fa)
            run.log_metrics(i + 1, {"rms": rms(prediction, T_grid), "n_rv": n_rv, "converged": float(converged)})
            if (i + 1) % every == 0 or i + 1 == len(X):
                estimates.append(prediction)
                estimate_steps.append(i + 1)
    final_rms = rms(prediction, T_grid)
    # the share of the per-sample fits (of every output) that max_iter stopped
    unconverged = stopped / (len(X) * len(getattr(fa, "estimators_", [fa])))
    run.log_metrics(len(X), {"final_rms": final_rms, "final_n_rv": n_rv, "unconverged_share": unconverged})
    log.info("%s seed=%d: %d RVs, RMS %.4f against the true curve", cfg.arm, cfg.seed, n_rv, final_rms)
    rv_sets = relevance_vector_sets(fa)
    run.log_npz("fit", X=X, T=T, X_grid=X_grid, T_grid=T_grid, final=prediction,
                estimates=np.stack(estimates), estimate_steps=np.array(estimate_steps),
                **{f"rv_{k}": np.asarray(r).reshape(-1, X.shape[1]) for k, r in enumerate(rv_sets)})


# --------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------
def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import PaperNotes, Rendered, curves_by_arm, plot_band

    history = runs.metric_history(["rms", "n_rv"])
    arms = [a for a in ARMS if a in runs.arms]
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    for ax, arm, letter in zip(axes[0], ARMS, "abc"):
        ax.set_title(f"({letter}) {arm}")
        if arm not in arms:
            ax.text(0.5, 0.5, "no runs", ha="center", transform=ax.transAxes)
            continue
        first = runs.of_arm(arm).iloc[0]
        _draw_fit(ax, runs.npz(first.run_id, "fit"), f"seed {first.seed}")
    curves = {"rms": curves_by_arm(history, "rms"), "n_rv": curves_by_arm(history, "n_rv")}
    for ax, key, ylabel in ((axes[1][0], "rms", "RMS error vs true curve"), (axes[1][1], "n_rv", "number of RVs")):
        for arm in arms:
            steps, values = curves[key][arm]
            plot_band(ax, steps, values, label=arm)
        ax.set_xlabel("samples seen")
        ax.set_ylabel(ylabel)
        ax.legend()
    ax = axes[1][2]
    final = runs.frame
    for i, arm in enumerate(arms):
        counts = final[final.arm == arm]["metrics.final_n_rv"]
        ax.scatter(np.full(len(counts), i) + np.linspace(-0.1, 0.1, len(counts)), counts, s=14)
        ax.scatter([i], [PAPER_RVS[arm]], marker="*", s=160, color="k", label="dissertation" if i == 0 else None)
    ax.set_xticks(range(len(arms)), arms)
    ax.set_ylabel("final number of RVs (one dot per run)")
    ax.legend()
    fig.suptitle(f"fig-3.1: online RVMs on the sine curve ({runs.profile}, {len(runs)} runs); "
                 "bands: 95% bootstrap CI of the mean")
    fig.tight_layout()

    data = history.pivot_table(index=["arm", "seed", "step"], columns="key", values="value").reset_index()
    if "metrics.unconverged_share" in final:
        shares = ", ".join(f"{a} {100 * final[final.arm == a]['metrics.unconverged_share'].mean():.0f}%"
                           for a in arms)
        notes = (f"Each sample's fit is warm-started from the previous RVs and runs for at most "
                 f"max_iter = {runs.param('fa.max_iter')} iterations (chapter 3 gives no bound; the configs read "
                 f"chapters 4–6's maximum per RVM training as per sample); that bound stopped {shares} of "
                 f"the per-sample fits before the stopping rule.")
    else:
        notes = ""
    return Rendered(figure=fig, data=data, claims=_claims(runs, arms), notes=notes,
                    paper_notes=PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS, commits=PAPER_NOTES_COMMITS))


def _draw_fit(ax, fit, label: str) -> None:
    X, T, Xg, Tg = fit["X"][:, 0], fit["T"], fit["X_grid"][:, 0], fit["T_grid"]
    shades = (("tab:red", "mistyrose"), ("tab:purple", "thistle"))
    for k in range(T.shape[1]):
        line, light = shades[k % 2]
        ax.scatter(X, T[:, k], s=8, color="tab:blue", alpha=0.6, label="data" if k == 0 else None)
        for estimate in fit["estimates"][:-1]:
            ax.plot(Xg, estimate[:, k], color=light, linewidth=0.8)
        ax.plot(Xg, Tg[:, k], "k--", linewidth=0.8, label="true curve" if k == 0 else None)
        ax.plot(Xg, fit["final"][:, k], color=line, label=f"final fit (output {k})" if T.shape[1] > 1 else "final fit")
        rv = fit[f"rv_{k}"][:, 0]
        nearest = np.abs(X[None, :] - rv[:, None]).argmin(axis=1)  # RVs are training inputs
        ax.scatter(rv, T[nearest, k], s=40, color=line, edgecolor="k", zorder=5,
                   label=f"RVs ({sum(len(fit[f'rv_{j}']) for j in range(T.shape[1]))})" if k == 0 else None)
    ax.set_xlabel(f"x ({label})")
    ax.set_ylabel("t")
    ax.legend(fontsize=7, loc="lower left")


def _claims(runs, arms):
    from sbrl.report import Claim, Evidence

    final = runs.frame

    def per_run(arm, metric):
        """The arm's runs' final value of ``metric`` (logged after the last sample), by seed."""
        return final[final.arm == arm].set_index("seed")[f"metrics.{metric}"]

    n = runs.param("data.n_samples", default="")
    after = f"after all {n} samples" if n else "after the last sample"
    claims = []
    if all(a in arms for a in ARMS):
        rv = {a: per_run(a, "final_n_rv") for a in ARMS}
        measured = ", ".join(f"{a} {rv[a].mean():.1f}" for a in ARMS) + " (mean final #RV)"
        # "8, 24, 41" RVs (fig. 3.1): the claim is their order, oRVM < boRVM < moRVM, so both
        # gaps must be positive (threshold > 0 in CATALOGUE.md); the counts themselves are
        # far smaller here (the paper notes)
        evidence = Evidence(
            statistic=f"smaller of the two gaps in mean final #RV ({after}): "
                      "boRVM − oRVM and moRVM − boRVM",
            samples=(rv["orvm"], rv["borvm"], rv["morvm"]),
            fn=lambda o, b, m: min(b.mean() - o.mean(), m.mean() - b.mean()))
        claims.append(Claim("C-3.1-rv-order", "#RV oRVM < boRVM < moRVM (8, 24, 41)", measured,
                            note="the order is checked, not the dissertation's counts", evidence=evidence))
    else:
        claims.append(Claim("C-3.1-rv-order", "#RV oRVM < boRVM < moRVM (8, 24, 41)", "needs all three arms"))

    if "orvm" in arms and "borvm" in arms:
        o, b = per_run("orvm", "final_rms"), per_run("borvm", "final_rms")
        common = o.index.intersection(b.index)
        wins = int((b[common] < o[common]).sum())
        measured = (f"RMS boRVM {b.mean():.4f} vs oRVM {o.mean():.4f} (mean); "
                    f"boRVM lower in {wins}/{len(common)} seeds")
        # the oRVM's fit is "a bit away from the true value", the boRVM's an "improved
        # regression curve" (pp. 38-39): any reduction of the error (threshold > 0)
        evidence = Evidence(
            statistic=f"mean final RMS error against the true curve ({after}), oRVM − boRVM",
            samples=(o, b), fn=lambda o, b: o.mean() - b.mean())
        claims.append(Claim("C-3.1-buffer-accuracy", "boRVM (l = 25) fits better than oRVM", measured,
                            evidence=evidence))
    else:
        claims.append(Claim("C-3.1-buffer-accuracy", "boRVM (l = 25) fits better than oRVM",
                            "needs the oRVM and boRVM arms"))
    return claims
