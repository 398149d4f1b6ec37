"""Pole balancing learning curves: RVM-RL vs neural fitted Q vs GPTD (Figure 4.6, section 4.2.2).

After every minibatch, greedy 1000-step episodes of the current Q from 3 fixed start states
(near upright, drawn once from the env's start distribution) give the average reward per
step; 1.0 means the pole stayed within π/3 of upright for the whole episode. RVM-RL learns
for 100 minibatches, NN and GPTD for 200; "reaches" is read as a mean (over runs) of at
least 0.9 over the last 10 minibatches of the window.
"""

from __future__ import annotations

from experiments._rl import run_minibatch_job
from experiments.fig_4_3 import COLORS, LABELS, minibatch_xlabel, protocol_notes  # the same arms

CLAIMS = ("C-4.6-rvm-balances", "C-4.6-baselines-need-more")
NEAR_ONE, WINDOW = 0.9, 10

run = run_minibatch_job

#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = "the 30 paper runs (3 arms × 10 seeds) of 2026-12-12 whose report was committed in 1ce0382"
PAPER_NOTES = """\
- **RVM-RL does not learn to balance in 100 minibatches here.** With c = 0.1 every accepted
  minibatch RVM moves the target only a tenth of the way, and the union of snapshot bases
  grows by ~20 RVs per minibatch to about 2000 (weights of old bases fade as 0.9^k but never
  vanish); the greedy policy stays at an average reward of about 0.45 (the pole kept within
  π/3 of upright for under half of the 1000 steps). Our pilots with the kernel 12× wider
  (γ_k = 1 on [0, 1]-scaled inputs instead of standardised ones) did no better. The text
  gives neither the RMSE threshold τ nor the normalisation bounds of the velocities, which
  both shape what the minibatch RVMs can fit; we have not found a setting that reproduces
  Figure 4.6's curve.
- **Neural fitted Q learns it** (10 hidden units × 2, 80 SCG iterations): an average reward
  of 0.85 over minibatches 91-100 and 0.91 over 191-200, the dissertation's "not within 100,
  by 200" for NN. GPTD with the published γ_k = 1e-5 has a nearly constant kernel and a
  handful of bases, and stays at 0.41 throughout, so the claim fails on GPTD.
"""


def level_at(values, minibatch: int, window: int = WINDOW) -> float:
    """Mean over runs of the mean reward over the ``window`` minibatches ending at ``minibatch``
    (the learning curves include step 0, the untrained agent)."""
    end = min(minibatch, values.shape[1] - 1)
    return float(values[:, max(1, end - window + 1): end + 1].mean())


def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import Claim, PaperNotes, Rendered, curves_by_arm, plot_band

    history = runs.metric_history(["mean_reward", "n_rv", "accepted"])
    curves = curves_by_arm(history, "mean_reward")
    fig, ax = plt.subplots(figsize=(10, 4.8))
    for arm in ("rvm", "nn", "gptd"):
        if arm in curves:
            plot_band(ax, *curves[arm], label=LABELS[arm], color=COLORS[arm])
    if "rvm" in curves:  # the end of RVM-RL's run, the dissertation's 100 minibatches
        ax.axvline(curves["rvm"][1].shape[1] - 1, color="grey", linestyle=":", linewidth=1)
    ax.set_xlabel(minibatch_xlabel(runs))
    ax.set_ylabel("average reward per step (greedy)")
    ax.set_ylim(-0.02, 1.05)
    ax.set_title(f"fig-4.6: pole balancing ({runs.profile}, {len(runs)} runs; 95% bootstrap band)")
    ax.legend()
    fig.tight_layout()
    data = history.pivot_table(index=["arm", "seed", "step"], columns="key", values="value").reset_index()
    bases = {a: c for a, c in curves_by_arm(history, "n_rv").items() if a in ("rvm", "gptd")}
    notes = protocol_notes(runs, curves, bases, ("rvm", "nn", "gptd"), curves_by_arm(history, "accepted").get("rvm"))
    paper_notes = PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS)

    if not all(a in curves for a in LABELS):
        return Rendered(fig, data, [Claim(c, "", "needs the rvm, nn and gptd arms", None) for c in CLAIMS],
                        notes=notes, paper_notes=paper_notes)
    half = curves["rvm"][1].shape[1] - 1  # 100 at paper scale
    full = curves["nn"][1].shape[1] - 1   # 200 at paper scale
    rvm = level_at(curves["rvm"][1], half)
    nn_half, nn_full = level_at(curves["nn"][1], half), level_at(curves["nn"][1], full)
    g_half, g_full = level_at(curves["gptd"][1], half), level_at(curves["gptd"][1], full)
    claims = [
        Claim("C-4.6-rvm-balances", "RVM-RL reaches an average reward near 1.0 within 100 minibatches",
              f"RVM-RL {rvm:.3f} (minibatches {max(1, half - WINDOW + 1)}-{half})", bool(rvm >= NEAR_ONE),
              note=f"near 1.0 = at least {NEAR_ONE}, mean over runs and the last {min(WINDOW, half)} minibatches"),
        Claim("C-4.6-baselines-need-more", "NN and GPTD do not within 100 minibatches; they do by 200",
              f"NN {nn_half:.3f} at {half}, {nn_full:.3f} at {full}; GPTD {g_half:.3f} at {half}, {g_full:.3f} at {full}",
              bool(nn_half < NEAR_ONE and g_half < NEAR_ONE and nn_full >= NEAR_ONE and g_full >= NEAR_ONE)),
    ]
    return Rendered(figure=fig, data=data, claims=claims, notes=notes, paper_notes=paper_notes)
