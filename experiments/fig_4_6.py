"""Pole balancing learning curves: RVM-RL vs neural fitted Q vs GPTD (Figure 4.6, section 4.2.2).

After every minibatch, greedy 1000-step episodes of the current Q from 3 fixed start states
(near upright, drawn once from the env's start distribution) give the average reward per
step; 1.0 means the pole stayed within π/3 of upright for the whole episode. RVM-RL learns
for 100 minibatches, NN and GPTD for 200. "Reaches" is read on each run's mean reward over
the last 10 minibatches of the window, averaged over runs: "near 1.0" is at least 0.9 (the
threshold of C-4.6-rvm-balances in CATALOGUE.md, which C-4.6-baselines-need-more shares).

The curves show the mean over runs with its 95% band and, dashed, the interquartile mean:
though bounded in [0, 1], the reward is bimodal over runs (a run learns to balance or it does
not), so one failed run moves the mean: in the paper report of commit fae9852 one NN run of
ten stayed at 0.29 while seven held 1.0 (mean 0.91, interquartile mean 0.98 at the end).
"""

from __future__ import annotations

import numpy as np

from experiments._rl import run_minibatch_job
from experiments.fig_4_3 import (COLORS, FIT_KEYS, LABELS, minibatch_xlabel, plot_iqm,  # the same arms
                                  protocol_notes)

CLAIMS = ("C-4.6-rvm-balances", "C-4.6-baselines-need-more")
WINDOW = 10  # minibatches: a run's level at minibatch m is its mean reward over m - 9 .. m

run = run_minibatch_job

#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = ("the 80 paper runs (3 arms × 10 seeds, and the readings' RVM-RL and NN runs) of 2026-12-15 "
                    "at commit 727c4a0")
PAPER_NOTES_COMMITS = ("727c4a0",)
PAPER_NOTES = """\
- **RVM-RL does not learn to balance in 100 minibatches under any reading**: an average
  reward of 0.46 [0.37, 0.55] over minibatches 91-100 (the pole within π/3 of upright for
  under half of the 1000 steps), 0.40-0.50 under the other readings. The target never gets
  near what balancing needs: with γ = 0.99 and a reward of 1 per balanced step, Q of a good
  policy is near 1/(1 − γ) = 100, but the mean Bellman target reaches 5.5 after 100
  minibatches. With c = 0.1 each accepted RVM moves the target FA a tenth of the way towards
  a fit of r + γ max Q_FA, so Q climbs from 0 towards its fixed point by about a tenth of the
  remaining distance per minibatch at best. Taking the targets from the last accepted RVM
  instead (`target_last_rvm`) lets them grow faster (29 after 100 minibatches) but the
  policy is no better (0.50).
- **The other readings change little**: the scale-free RMSE filter accepts the same fits as
  τ = 0.5 (every fit is accepted under both: identical runs); the latest RVM's RVs only
  (`transfer_latest`) 0.45; discarded RVs set to zero (`discard_zero`) 0.40 with fewer bases
  (267 instead of 383). Every fit stops at the 100-iteration cap.
- **Neural fitted Q learns it** (10 hidden units × 2, 80 SCG iterations): 0.85 over
  minibatches 91-100 and 0.91 over 191-200, the dissertation's "not within 100, by 200" for
  NN. GPTD with the published γ_k = 1e-5 has a nearly constant kernel and 6 bases and stays
  at 0.41 throughout, so C-4.6-baselines-need-more fails on GPTD. Re-initialising the
  network every minibatch (`nn_reinit`) keeps NN from learning.
"""


def per_run_level(values, minibatch: int, window: int = WINDOW):
    """Each run's mean reward over the ``window`` minibatches ending at ``minibatch`` (the
    learning curves include step 0, the untrained agent, which no window covers)."""
    end = min(minibatch, values.shape[1] - 1)
    return values[:, max(1, end - window + 1): end + 1].mean(axis=1)


def near_one() -> float:
    """What "near the optimal average reward of 1.0" means: C-4.6-rvm-balances's threshold."""
    from sbrl.report.verdicts import threshold_value

    return threshold_value("C-4.6-rvm-balances")


def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import Claim, Evidence, PaperNotes, Rendered, curves_by_arm, plot_band
    from sbrl.report.verdicts import margins

    history = runs.metric_history(["mean_reward", "n_rv", "accepted"] + FIT_KEYS)
    curves = curves_by_arm(history, "mean_reward")
    fig, ax = plt.subplots(figsize=(10, 4.8))
    for arm in ("rvm", "nn", "gptd"):
        if arm in curves:
            plot_band(ax, *curves[arm], label=f"{LABELS[arm]} mean", color=COLORS[arm])
            plot_iqm(ax, *curves[arm], label=f"{LABELS[arm]} IQM", color=COLORS[arm])
    if "rvm" in curves:  # the end of RVM-RL's run, the dissertation's 100 minibatches
        ax.axvline(curves["rvm"][1].shape[1] - 1, color="grey", linestyle=":", linewidth=1)
    ax.set_xlabel(minibatch_xlabel(runs))
    ax.set_ylabel("average reward per step (greedy)")
    ax.set_ylim(-0.02, 1.05)
    ax.set_title(f"fig-4.6: pole balancing ({runs.profile}, {len(runs)} runs): mean with 95% bootstrap band;\n"
                 "dashed: interquartile mean over runs (a run balances or it does not: one failed run moves the mean)",
                 fontsize=10)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    data = history.pivot_table(index=["arm", "seed", "step"], columns="key", values="value").reset_index()
    notes = protocol_notes(runs, curves, ("rvm", "nn", "gptd"), history)
    paper_notes = PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS, commits=PAPER_NOTES_COMMITS)

    if not all(a in curves for a in LABELS):
        return Rendered(fig, data, [Claim(c, "", "needs the rvm, nn and gptd arms") for c in CLAIMS],
                        notes=notes, paper_notes=paper_notes)
    half = curves["rvm"][1].shape[1] - 1  # 100 at paper scale
    full = curves["nn"][1].shape[1] - 1   # 200 at paper scale
    w, w_full = min(WINDOW, half), min(WINDOW, full)
    level = near_one()
    rvm = per_run_level(curves["rvm"][1], half)
    nn_half, nn_full = per_run_level(curves["nn"][1], half), per_run_level(curves["nn"][1], full)
    g_half, g_full = per_run_level(curves["gptd"][1], half), per_run_level(curves["gptd"][1], full)

    def reaching(per_run) -> str:
        return f"{int((per_run >= level).sum())}/{len(per_run)}"

    # RVM-RL's "fast learning to balance the pole most of the time" within its 100
    # minibatches (§4.2.2, p. 60): its mean level at the end of its run near the optimum 1.0
    balances = Evidence(
        statistic=f"each run's mean reward over minibatches {half - w + 1}-{half}; mean over RVM-RL's runs",
        samples=(rvm,), fn=lambda r: r.mean())
    # NN and GPTD "fail to learn within 100 mini-batches … need twice as many samples"
    # (§4.2.2, pp. 59-60): below the same level at 100, at or above it at 200, for both; the
    # smallest of the four margins decides. A run's levels at 100 and at 200 are one row of
    # its arm's stratum (resampled together).
    need_more = Evidence(
        statistic=f"each run's mean reward over minibatches {half - w + 1}-{half} and {full - w_full + 1}-{full}; "
                  f"the smallest margin of the means over runs, {level:g} − level at {half} and level at {full} − "
                  f"{level:g}, of NN and of GPTD",
        samples=(np.column_stack([nn_half, nn_full]), np.column_stack([g_half, g_full])),
        fn=lambda nn, gptd: margins((nn[:, 0].mean(), "<", level), (gptd[:, 0].mean(), "<", level),
                                    (nn[:, 1].mean(), ">=", level), (gptd[:, 1].mean(), ">=", level)))
    claims = [
        Claim("C-4.6-rvm-balances", "RVM-RL reaches an average reward near 1.0 within 100 minibatches",
              f"RVM-RL {rvm.mean():.3f} (minibatches {half - w + 1}-{half})", evidence=balances,
              note=f"runs at or above {level:g} on their own: {reaching(rvm)}"),
        Claim("C-4.6-baselines-need-more", "NN and GPTD do not within 100 minibatches; they do by 200",
              f"NN {nn_half.mean():.3f} at {half}, {nn_full.mean():.3f} at {full}; GPTD {g_half.mean():.3f} at {half}, "
              f"{g_full.mean():.3f} at {full}", evidence=need_more,
              note=f"runs at or above {level:g} on their own: NN {reaching(nn_half)} at {half}, {reaching(nn_full)} "
                   f"at {full}; GPTD {reaching(g_half)} at {half}, {reaching(g_full)} at {full}"),
    ]
    return Rendered(figure=fig, data=data, claims=claims, notes=notes, paper_notes=paper_notes)
