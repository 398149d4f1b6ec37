"""Mountain car learning curves: RVM-RL vs neural fitted Q vs GPTD (Figure 4.3, section 4.2.1).

Every arm learns for 200 minibatches of 1000 samples; after each, greedy episodes of its
current Q from 10 fixed start states (the same for every arm and run) measure the steps to
the goal (1000 when it never gets there). The curves are the mean over 10 runs with a 95%
bootstrap band and, dashed, the interquartile mean: the cap at 1000 makes the steps skewed
over runs (a run whose policy fails from some start state pays 1000 steps for it).

"At the end" and "late phase" mean the last 10 and the last 50 minibatches. Each claim is
decided by a statistic over each run's value of that window (its mean steps, or the std of
its steps), compared across arms with a 95% interval over seeds (sbrl.report.verdicts).
"""

from __future__ import annotations

import numpy as np

from experiments._rl import run_minibatch_job
from experiments.table_4_1 import PAPER as TABLE_4_1

#: the mean RV count of the dissertation's mountain-car RVM-RL agents (Table 4.1)
PAPER_RVS = TABLE_4_1["RVM"][0]
CLAIMS = ("C-4.3-rvm-fewest-steps", "C-4.3-nn-oscillates", "C-4.3-gptd-stable-slower")
LABELS = {"rvm": "RVM-RL", "nn": "NN (fitted Q)", "gptd": "GPTD"}
COLORS = {"rvm": "tab:blue", "nn": "tab:orange", "gptd": "tab:green"}
#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = ("the 70 paper runs (3 arms × 10 seeds, and the readings' RVM-RL and NN runs) of 2026-12-16 "
                    "and the primary reading's extra seeds 10-43 of all three arms (102 runs)")
PAPER_NOTES_COMMITS = ("c7b0cee", "769ffeb", "3340046")
PAPER_NOTES = """\
- **RVM-RL does not need the fewest steps.** At the text's 10 seeds RVM-RL ends at 261.6
  steps (last 10 minibatches) against neural fitted Q's 76.3: −185 [−462, 2] steps,
  inconclusive because two of the ten RVM-RL runs end far from the goal. On 44 seeds per
  arm (seeds 10-43 added as a labelled extra arm) it **fails**: RVM-RL 132.2 against NN's
  73.0, −59 [−124, −12]. Most RVM-RL runs are good — 37 of 44 end under 100 steps, median
  80.2 — but NN's median is 68.8 and no NN run ends above 500 steps (2 RVM-RL runs do).
- **Determinism across machines.** These runs were made on another machine than the
  report committed before (2026-12-15), whose 10 RVM-RL seeds ended at 80.8 steps: the same
  seed's run agrees bit for bit up to minibatch 7 and then differs (the BLAS kernels of the
  two CPUs round differently, and a run amplifies a last-digit change). The 10-seed means of
  RVM-RL are therefore fragile (80.8 there, 261.6 here); the 44-seed verdict is the one to
  trust.
- **Nobody is stable.** Late in the run (last 50 minibatches) 8 of 10 NN runs have an
  evaluation above twice their late median, and so do 3 RVM-RL runs; 4 RVM-RL runs are
  frozen (every late fit rejected). NN's within-run std (28.6) is within noise of RVM-RL's
  (21.0): C-4.3-nn-oscillates is inconclusive at 10 seeds and still at 44 (−18 [−43, 2]:
  on more seeds RVM-RL varies more, 42.5, than NN, 24.8).
- **GPTD is stable and slower**: 623 steps at 10 seeds (inconclusive on the stability
  margin), 701 steps and a late std of 5.2 at 44 seeds, where C-4.3-gptd-stable-slower holds
  (20 [9, 29]). With γ_k = 0.01 the kernel is nearly constant over the normalised inputs; the
  dictionary keeps 3-4 bases and 29 of 44 runs never reach the goal at the end.
- **The RMSE filter freezes runs**: it accepted 58% of RVM-RL's fits and 6 of 10 runs rejected
  every fit of their last 10 minibatches or more; 98% of the fits stop at the text's
  100-iteration cap; the mean Bellman target falls from −5.2 to −22.9 as Q grows, which is what
  an absolute τ meets. The scale-free filter (`tau_relative`) never freezes a run, ends at
  81.6 steps, but varies far more (late std 66.2: C-4.3-nn-oscillates fails under it on 44
  seeds of the other arms).
- **Transfer.** With the latest RVM's RVs only (`transfer_latest`) RVM-RL ends at 196 steps
  with 21 RVs (13-29) and C-4.3-rvm-fewest-steps fails clearly (−120 [−203, −51]); the
  primary's accumulated snapshot memory gives 88 RVs (69-106), 45% of the transferred RVs
  staying RVs of the next fit. `target_last_rvm` (c = 1, so the last accepted RVM is the
  target FA up to rounding) ends at 190.9: the two readings differ only in the last digits,
  and their runs still drift apart, another measure of how sensitive one run is.
- **Re-initialising the network every minibatch** (`nn_reinit`) leaves NN far from the goal
  (677 steps at the end, late std 309): all three claims then hold, but only because NN no
  longer learns; with 20 SCG iterations per minibatch a fresh network cannot fit the targets,
  which supports the primary reading (a warm-started network).
"""
END, LATE = 10, 50  # minibatches averaged for "at the end"; window of the late phase

run = run_minibatch_job


def late_statistics(curves, end: int = END, late: int = LATE):
    """Per arm, each run's ``final`` (its mean steps over the last ``end`` minibatches) and
    ``variation`` (its within-run std of the steps over the last ``late`` minibatches), as
    arrays over runs; ``final_mean`` and ``variation_mean`` are their means over runs."""
    stats = {}
    for arm, (steps, values) in curves.items():
        final, variation = values[:, -end:].mean(axis=1), values[:, -late:].std(axis=1)
        stats[arm] = {"final": final, "variation": variation, "final_mean": float(final.mean()),
                      "variation_mean": float(variation.mean()), "runs": values.shape[0]}
    return stats


def runs_where(mask) -> str:
    """``"7 of 10"``: how many runs a per-run boolean array marks."""
    mask = np.asarray(mask, dtype=bool)
    return f"{int(mask.sum())} of {len(mask)}"


SPIKE = 2.0   # a late evaluation above SPIKE × the run's late median steps is a collapse
JITTER = 0.05  # a late within-run std above JITTER × the run's late mean steps is oscillation
KINDS = ("frozen", "collapsing", "oscillating", "steady")


def late_behaviour(values, accepted=None, late: int = LATE):
    """Each run's late phase (its last ``late`` minibatches of ``values``, runs × steps of
    steps-to-goal), in one of :data:`KINDS`, checked in that order:

    - ``frozen``: RVM-RL's filter rejected every fit of the window (``accepted``, runs × steps
      of the 0/1 metric, given for RVM-RL only), so its policy did not change;
    - ``collapsing``: some late evaluation above :data:`SPIKE` × the run's late median
      (a policy that breaks for some start states, then recovers or not);
    - ``oscillating``: late within-run std above :data:`JITTER` × its late mean;
    - ``steady``: the rest."""
    import numpy as np

    window = values[:, -late:]
    kinds = []
    for i, row in enumerate(window):
        median = float(np.median(row))
        if accepted is not None and not (accepted[i, -late:] > 0.5).any():
            kinds.append("frozen")
        elif row.max() > SPIKE * median:
            kinds.append("collapsing")
        elif row.std() > JITTER * row.mean():
            kinds.append("oscillating")
        else:
            kinds.append("steady")
    return kinds


def behaviour_counts(kinds) -> str:
    """``frozen 4, collapsing 3, steady 3 (of 10 runs)``."""
    counts = [(k, sum(1 for x in kinds if x == k)) for k in KINDS]
    return ", ".join(f"{k} {n}" for k, n in counts if n) + f" (of {len(kinds)} runs)"


def plot_iqm(ax, steps, values, label: str, color=None) -> None:
    """The interquartile mean over runs (axis 0 of ``values``: the mean of the middle half
    of the runs at each step) as a dashed line: robust where a few runs are far off."""
    from scipy.stats import trim_mean

    ax.plot(steps, trim_mean(values, 0.25, axis=0), color=color, linestyle="--", linewidth=1, label=label)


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


#: The per-minibatch diagnostics of RVM-RL's fits that the notes summarise (sbrl.agents.fitted_q).
FIT_KEYS = ["transferred", "transferred_kept", "converged", "target_mean"]


def fit_notes(history, arm: str = "rvm") -> str:
    """RVM-RL's fits in these runs, from the per-minibatch metrics of :data:`FIT_KEYS`: the
    share of transferred RVs that stay RVs of the next fit, the share of fits the iteration
    cap stopped, and the mean Bellman target early and late ("" if not logged)."""
    import numpy as np

    from sbrl.report import curves_by_arm

    rows = []
    got = {k: curves_by_arm(history, k).get(arm) for k in FIT_KEYS}
    if got["transferred"] is not None and got["transferred_kept"] is not None:
        sent, kept = got["transferred"][1], got["transferred_kept"][1]
        rows.append(f"transferred RVs that stay RVs of the next fit: {100 * kept.sum() / max(sent.sum(), 1):.0f}% "
                    f"(snapshot memory at the end: {sent[:, -1].mean():.0f} transitions, mean over runs)")
    if got["converged"] is not None:
        capped = 1.0 - got["converged"][1]
        rows.append(f"fits stopped by the iteration cap: {100 * capped.mean():.0f}% (runs {100 * capped.mean(axis=1).min():.0f}"
                    f"–{100 * capped.mean(axis=1).max():.0f}%)")
    if got["target_mean"] is not None:
        y = got["target_mean"][1]
        k = min(10, y.shape[1])
        rows.append(f"mean Bellman target: {np.mean(y[:, :k]):.2f} over the first {k} minibatches, "
                    f"{np.mean(y[:, -k:]):.2f} over the last {k}")
    return ("- RVM-RL's fits: " + "; ".join(rows) + ".") if rows else ""


def protocol_notes(runs, curves, arms, history) -> str:
    """The data-derived notes of the minibatch figures (fig-4.3, fig-4.6), from the runs'
    params and metric ``history``: the counts of these runs, the bases the kernel arms end
    with (``n_rv``), RVM-RL's filter record (``accepted``, :func:`filter_notes`) and its
    fits (:func:`fit_notes`)."""
    from sbrl.report import counted, curves_by_arm

    bases = {a: c for a, c in curves_by_arm(history, "n_rv").items() if a in ("rvm", "gptd")}
    accepted = curves_by_arm(history, "accepted").get("rvm")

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
                    f"{'; '.join(ends)}. The dissertation's RVM-RL keeps {PAPER_RVS:g} RVs on average (Table 4.1).")
    if accepted is not None:
        rows.append(filter_notes(accepted))
    fits = fit_notes(history)
    if fits:
        rows.append(fits)
    return "\n".join(rows)


def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import PaperNotes, Rendered, curves_by_arm, plot_band

    history = runs.metric_history(["steps", "n_rv", "accepted"] + FIT_KEYS)
    curves = curves_by_arm(history, "steps")
    # the curves above the bases, one column: readable at a page's width
    fig, (ax, ax_rv) = plt.subplots(2, 1, figsize=(9, 7.6), gridspec_kw={"height_ratios": [2, 1]})
    for arm in ("rvm", "nn", "gptd"):
        if arm in curves:
            plot_band(ax, *curves[arm], label=f"{LABELS[arm]} mean", color=COLORS[arm])
            plot_iqm(ax, *curves[arm], label=f"{LABELS[arm]} IQM", color=COLORS[arm])
    ax.set_xlabel(minibatch_xlabel(runs))
    ax.set_ylabel("steps to reach the goal (greedy)")
    ax.set_title(f"fig-4.3: mountain car ({runs.label}, {len(runs)} runs): mean with 95% bootstrap band;\n"
                 f"dashed: interquartile mean over runs (steps are capped at {runs.param('evaluation.max_steps')}, "
                 "so a few failed runs skew the mean)", fontsize=10)
    ax.legend(fontsize=8, ncol=2)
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
    accepted = curves_by_arm(history, "accepted")
    for arm, (_, values) in curves.items():
        # the accepted history starts at minibatch 1, the steps curve at 0 (the untrained agent)
        flags = accepted[arm][1] if arm in accepted and arm == "rvm" else None
        stats[arm]["kinds"] = late_behaviour(values[:, 1:], flags, late)
    data = history.pivot_table(index=["arm", "seed", "step"], columns="key", values="value").reset_index()
    return Rendered(figure=fig, data=data, claims=_claims(stats, end, late),
                    notes=protocol_notes(runs, curves, ("rvm", "nn", "gptd"), history),
                    paper_notes=PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS, commits=PAPER_NOTES_COMMITS))


def _n(curves):
    return min(values.shape[1] for _, values in curves.values())


def _claims(stats, end: int = END, late: int = LATE):
    """The claims, each decided by a statistic over the per-run values of the arms (module
    sbrl.report.verdicts), against its threshold in CATALOGUE.md (``> 0`` for all three)."""
    from sbrl.report import Claim, Evidence
    from sbrl.report.verdicts import margins

    arms = ("rvm", "nn", "gptd")
    if not all(a in stats for a in arms):
        return [Claim(c, "", "needs the rvm, nn and gptd arms") for c in CLAIMS]
    measured = "; ".join(f"{LABELS[a]} {stats[a]['final_mean']:.1f} steps (late std {stats[a]['variation_mean']:.1f})"
                         for a in arms)
    final = {a: stats[a]["final"] for a in arms}          # per run: mean steps over the last `end`
    variation = {a: stats[a]["variation"] for a in arms}  # per run: std of the steps over the last `late`
    behaviour = (f"late phase per run (last {late} minibatches): "
                 + "; ".join(f"{LABELS[a]} {behaviour_counts(stats[a]['kinds'])}" for a in arms if "kinds" in stats[a])
                 + f" (frozen: every RVM-RL fit rejected; collapsing: an evaluation above {SPIKE:g}× the run's late "
                   f"median; oscillating: within-run std above {JITTER:.0%} of its late mean)")
    best_other = min(final["nn"].mean(), final["gptd"].mean())

    # RVM-RL "reaches the goal with the smallest number of steps" (§4.2.1, pp. 57-58): fewer
    # final steps than the better of the other two arms
    fewest = Evidence(
        statistic=f"each run's mean steps over the last {end} minibatches; mean over runs, min(NN, GPTD) − RVM-RL",
        samples=(final["rvm"], final["nn"], final["gptd"]),
        fn=lambda rvm, nn, gptd: min(nn.mean(), gptd.mean()) - rvm.mean())
    # NN "oscillates near the optimal point" (§4.2.1, p. 57): the largest late variation
    oscillates = Evidence(
        statistic=f"each run's std of the steps over the last {late} minibatches; mean over runs, "
                  "NN − max(RVM-RL, GPTD)",
        samples=(variation["rvm"], variation["nn"], variation["gptd"]),
        fn=lambda rvm, nn, gptd: nn.mean() - max(rvm.mean(), gptd.mean()))
    # GPTD: "stable convergence … a greater number of steps" (§4.2.1, p. 57): two
    # conditions, both in steps; the smaller margin decides. GPTD's final steps and late
    # variation are one stratum (columns of its runs), resampled together.
    stable_slower = Evidence(
        statistic=f"the smaller margin (in steps) of slower: GPTD − RVM-RL of the mean over runs of each run's mean "
                  f"steps over the last {end} minibatches, and stable: NN − GPTD of the mean over runs of each run's "
                  f"std of the steps over the last {late}",
        samples=(final["rvm"], np.column_stack([final["gptd"], variation["gptd"]]), variation["nn"]),
        fn=lambda rvm_final, gptd, nn_var: margins(
            (gptd[:, 0].mean(), ">", rvm_final.mean()), (gptd[:, 1].mean(), "<", nn_var.mean())))
    return [
        Claim("C-4.3-rvm-fewest-steps", "RVM-RL needs the fewest steps at the end", measured, evidence=fewest,
              note=f"RVM-RL runs below the better other arm's mean final steps: "
                   f"{runs_where(final['rvm'] < best_other)}"),
        Claim("C-4.3-nn-oscillates", "NN oscillates near the optimum (largest late variation)", measured,
              evidence=oscillates, note=behaviour),
        Claim("C-4.3-gptd-stable-slower", "GPTD converges stably, to more steps than RVM-RL", measured,
              evidence=stable_slower,
              note=f"GPTD runs above RVM-RL's mean final steps: {runs_where(final['gptd'] > final['rvm'].mean())}; "
                   f"GPTD runs with a late std below NN's mean: "
                   f"{runs_where(variation['gptd'] < variation['nn'].mean())}"),
    ]
