"""Mountain car learning curves: RVM-RL vs neural fitted Q vs GPTD (Figure 4.3, section 4.2.1).

Every arm learns for 200 minibatches of 1000 samples; after each, greedy episodes of its
current Q from 10 fixed start states (the same for every arm and run) measure the steps to
the goal (1000 when it never gets there). The curves are the mean over 10 runs with a 95%
bootstrap band. "At the end" and "late phase" mean the last 10 and the last 50 minibatches.
"""

from __future__ import annotations

import numpy as np

from experiments._rl import run_minibatch_job

CLAIMS = ("C-4.3-rvm-fewest-steps", "C-4.3-nn-oscillates", "C-4.3-gptd-stable-slower")
LABELS = {"rvm": "RVM-RL", "nn": "NN (fitted Q)", "gptd": "GPTD"}
COLORS = {"rvm": "tab:blue", "nn": "tab:orange", "gptd": "tab:green"}
#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = "the 30 paper runs (3 arms × 10 seeds) of 2026-12-12 whose report was committed in 5f41f06"
PAPER_NOTES = """\
- **RVM-RL oscillates; neural fitted Q does not.** With c = 1 (section 4.2.1) the target FA
  is replaced by every accepted minibatch RVM, so each greedy evaluation follows an RVM fitted
  to one minibatch plus ~20 transferred RVs. Most minibatches give a policy that reaches the
  goal in 70-90 steps from all ten start states, but now and then one (often a minibatch
  dominated by a long unsuccessful stretch, whose Bellman targets vary little and so pass the
  RMSE filter easily) breaks the policy for a start state, which then costs 1000 steps: the
  late-phase std of RVM-RL comes from these single-minibatch collapses. The warm-started
  network changes a little per minibatch and settles near the optimum. This is the opposite
  of the dissertation's description (NN oscillating, RVM-RL stable).
- **GPTD stays slow.** With the published γ_k = 0.01 the kernel is nearly constant over the
  normalised state-action box; the ALD dictionary (ν = 0.1) keeps 3-4 bases, Q is almost
  linear in (s, a), and its greedy policy reaches the goal from some start states only.
- **Sparsity.** RVM-RL keeps about 20 RVs (the dissertation: 11.5 on average, Table 4.1).
"""
END, LATE = 10, 50  # minibatches averaged for "at the end"; window of the late phase

run = run_minibatch_job


def late_statistics(curves, end: int = END, late: int = LATE):
    """Per arm: mean steps over the last ``end`` minibatches (mean over runs) and the late
    variation, the within-run std over the last ``late`` minibatches (mean over runs)."""
    stats = {}
    for arm, (steps, values) in curves.items():
        stats[arm] = {"final": float(values[:, -end:].mean()),
                      "variation": float(values[:, -late:].std(axis=1).mean()),
                      "runs": values.shape[0]}
    return stats


def minibatch_xlabel(runs) -> str:
    """The x axis of a minibatch learning curve, with the runs' minibatch size."""
    return f"minibatch ({runs.param('agent.samples_per_minibatch')} samples each)"


def filter_notes(accepted, frozen_after: int = 10) -> str:
    """RVM-RL's RMSE filter in these runs, from ``accepted`` ((minibatches, runs × minibatches)
    of the per-minibatch 0/1 ``accepted`` metric): the share of fits it accepted, the last
    minibatch it accepted in each run, and the runs it froze (every fit of at least the last
    ``frozen_after`` minibatches rejected, so the policy stopped changing)."""
    steps, values = accepted
    n = int(steps[-1])
    rate = values.mean(axis=1)
    last = np.array([int(steps[np.flatnonzero(row > 0.5)[-1]]) if (row > 0.5).any() else 0 for row in values])
    window = min(frozen_after, max(1, n // 2))  # short (smoke) runs: half of them
    frozen = int(np.sum(last <= n - window))
    return (f"- RVM-RL's RMSE filter accepted {100 * rate.mean():.0f}% of the fits (runs {100 * rate.min():.0f}–"
            f"{100 * rate.max():.0f}%); the last accepted minibatch per run: {', '.join(map(str, last))} (of {n}); "
            f"{frozen} of {len(last)} runs rejected every fit of their final {window} minibatches or more "
            f"(their policy frozen).")


def protocol_notes(runs, curves, bases, arms, accepted=None) -> str:
    """The counts of these runs (from their params), the bases the kernel arms end with
    (``bases``: arm → (steps, runs × steps) of ``n_rv``) and RVM-RL's filter record
    (``accepted``, see :func:`filter_notes`): the data-derived notes of the minibatch
    figures (fig-4.3, fig-4.6)."""
    from sbrl.report import counted

    seeds = sorted({int(n) for n in runs.frame.groupby("arm").size()})
    per_arm = [f"{LABELS.get(a, a)} {runs.param('agent.n_minibatches', a)}" for a in arms if a in curves]
    rows = ["## These runs", "",
            f"- Minibatches per run: {', '.join(per_arm)}, of {runs.param('agent.samples_per_minibatch')} samples; "
            f"{counted('/'.join(map(str, seeds)), 'seed')} per arm. After every minibatch, greedy episodes from "
            f"{counted(runs.param('evaluation.n_start_states'), 'fixed start state')}, at most "
            f"{runs.param('evaluation.max_steps')} steps each (metric `{runs.param('evaluation.metric')}`)."]
    ends = [f"{LABELS.get(a, a)} {bases[a][1][:, -1].mean():.1f} (runs {bases[a][1][:, -1].min():.0f}–"
            f"{bases[a][1][:, -1].max():.0f})" for a in arms if a in bases]
    if ends:
        rows.append(f"- Bases at the end of the run (RVs of the target FA, GPTD's dictionary; mean over runs): "
                    f"{'; '.join(ends)}. The dissertation's RVM-RL keeps 11.5 RVs on average (Table 4.1).")
    if accepted is not None:
        rows.append(filter_notes(accepted))
    return "\n".join(rows)


def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import PaperNotes, Rendered, curves_by_arm, plot_band

    history = runs.metric_history(["steps", "n_rv", "accepted"])
    curves = curves_by_arm(history, "steps")
    fig, (ax, ax_rv) = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [2, 1]})
    for arm in ("rvm", "nn", "gptd"):
        if arm in curves:
            plot_band(ax, *curves[arm], label=LABELS[arm], color=COLORS[arm])
    ax.set_xlabel(minibatch_xlabel(runs))
    ax.set_ylabel("steps to reach the goal (greedy)")
    ax.set_title(f"fig-4.3: mountain car ({runs.profile}, {len(runs)} runs; 95% bootstrap band)")
    ax.legend()
    rv_curves = curves_by_arm(history, "n_rv")
    for arm in ("rvm", "gptd"):
        if arm in rv_curves:
            plot_band(ax_rv, *rv_curves[arm], label=LABELS[arm], color=COLORS[arm])
    ax_rv.set_xlabel("minibatch")
    ax_rv.set_ylabel("number of bases (RVs / GPTD dictionary)")
    ax_rv.legend()
    fig.tight_layout()

    # the curves start at step 0 (the untrained agent): the windows cover minibatches only
    n = max(_n(curves) - 1, 1) if curves else END
    end, late = min(END, n), min(LATE, n)
    stats = late_statistics(curves, end=end, late=late)
    data = history.pivot_table(index=["arm", "seed", "step"], columns="key", values="value").reset_index()
    return Rendered(figure=fig, data=data, claims=_claims(stats, end, late),
                    notes=protocol_notes(runs, curves, {a: rv_curves[a] for a in ("rvm", "gptd") if a in rv_curves},
                                         ("rvm", "nn", "gptd"), curves_by_arm(history, "accepted").get("rvm")),
                    paper_notes=PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS))


def _n(curves):
    return min(values.shape[1] for _, values in curves.values())


def _claims(stats, end: int = END, late: int = LATE):
    from sbrl.report import Claim

    have = all(a in stats for a in ("rvm", "nn", "gptd"))
    fmt = lambda a: f"{LABELS[a]} {stats[a]['final']:.1f} steps (late std {stats[a]['variation']:.1f})"
    if not have:
        missing = "needs the rvm, nn and gptd arms"
        return [Claim(c, "", missing, None) for c in CLAIMS]
    measured = "; ".join(fmt(a) for a in ("rvm", "nn", "gptd"))
    rvm, nn, gptd = stats["rvm"], stats["nn"], stats["gptd"]
    return [
        Claim("C-4.3-rvm-fewest-steps", "RVM-RL needs the fewest steps at the end", measured,
              bool(rvm["final"] < nn["final"] and rvm["final"] < gptd["final"]),
              note=f"final = mean over the last {end} minibatches and all runs"),
        Claim("C-4.3-nn-oscillates", "NN oscillates near the optimum (largest late variation)", measured,
              bool(nn["variation"] > rvm["variation"] and nn["variation"] > gptd["variation"]),
              note=f"variation = within-run std of the steps over the last {late} minibatches, mean over runs"),
        Claim("C-4.3-gptd-stable-slower", "GPTD converges stably, to more steps than RVM-RL", measured,
              bool(gptd["final"] > rvm["final"] and gptd["variation"] < nn["variation"]),
              note="stable = late variation below NN's; slower = more final steps than RVM-RL"),
    ]
