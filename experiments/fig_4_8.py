"""Snapshots over the Q surface: Q contours per action with the RVs (Figure 4.8).

The dissertation's trained mountain-car agent keeps 12 RVs: 3, 5 and 4 for the actions −1,
0 and +1. We count the bases of every seed's final target FA and how they spread over the
actions; "about a dozen" is read as a mean within a factor of two of 12 (6 to 24), "spread
over all three actions" as RVs for every action in at least half of the runs. The claim is
decided by the smaller of the two margins (:func:`sbrl.report.verdicts.margins`), against
``>= 0`` (CATALOGUE.md): both conditions met, their boundaries included.
"""

from __future__ import annotations

import numpy as np

from experiments import _qmap

CLAIMS = ("C-4.8-few-snapshots",)
run = _qmap.run  # the job: Q on a grid from fig-4.3's agent
#: the dissertation's agent keeps 12 RVs (§4.3, p. 62); "about a dozen": a mean count
#: within a factor FACTOR of DOZEN
DOZEN, FACTOR = 12.0, 2.0
#: how the dissertation's 12 RVs split over the actions −1, 0 and +1 (§4.3)
PAPER_PER_ACTION = (3, 5, 4)
#: its 12 = 3 + 5 + 4 RVs cover all three actions: RVs for every action in at least this
#: share of the runs
SPREAD = 0.5


def dozen_margin(mean_rv: float) -> float:
    """log2(FACTOR) − |log2(mean_rv / DOZEN)|: ≥ 0 when the mean is within a factor FACTOR of a
    dozen. A mean below one RV counts as one (the margin stays finite, and negative)."""
    return float(np.log2(FACTOR) - abs(np.log2(max(mean_rv, 1.0) / DOZEN)))


def report(runs):
    import matplotlib.pyplot as plt
    import pandas as pd
    from matplotlib.ticker import MaxNLocator

    from sbrl.report import Claim, Evidence, Rendered
    from sbrl.report.verdicts import margins

    first = runs.frame.iloc[0]
    q = runs.npz(first.run_id, "qmap")
    # one colour scale for the three actions, so that their surfaces compare; one colorbar
    low, high = float(q["Q"].min()), float(q["Q"].max())
    levels = np.linspace(low, high if high > low else low + 1.0, 21)  # (a flat Q: one colour)
    fig, axes = plt.subplots(1, 3, figsize=(9.2, 3.9), sharey=True, layout="constrained")
    for k, ax in enumerate(axes):
        a = float(q["action_values"][k])
        cs = ax.contourf(q["positions"], q["velocities"], q["Q"][k], levels=levels, cmap="viridis")
        mine = np.isclose(q["centres"][:, -1], a) if len(q["centres"]) else np.zeros(0, bool)
        ax.scatter(q["centres"][mine, 0], q["centres"][mine, 1], color="white", edgecolor="k", s=22, linewidth=0.7)
        ax.set_title(f"({'abc'[k]}) {_qmap.action_name(a)}: {int(mine.sum())} RVs", fontsize=9)
        ax.set_xlabel("position")
        ax.tick_params(labelsize=8)
    axes[0].set_ylabel("velocity")
    fig.suptitle(f"fig-4.8: Q(s, a) of RVM-RL on mountain car with its RVs (white); seed {first.seed}, the first of "
                 f"{runs.frame.seed.nunique()} ({runs.label})", fontsize=10)
    bar = fig.colorbar(cs, ax=list(axes), fraction=0.03, pad=0.01, ticks=MaxNLocator(6))
    bar.set_label(_qmap.Q_LABEL, fontsize=8)
    bar.ax.tick_params(labelsize=8)

    cols = sorted(c for c in runs.frame.columns if c.startswith("metrics.n_rv")) + ["metrics.actions_with_rvs"]
    data = runs.frame[["seed", *cols]].rename(columns=lambda c: c.replace("metrics.", ""))
    n_rv = data["n_rv"].to_numpy(float)                               # per run: RVs of the final target FA
    all_three = (data["actions_with_rvs"] == 3).to_numpy(float)       # per run: 1 if every action has RVs
    per_action = " + ".join(f"{data[f'n_rv_action_{k}'].mean():.1f}" for k in range(3))
    # a run's count and its spread are one row of the stratum (resampled together)
    evidence = Evidence(
        statistic=f"the smaller margin of about a dozen: log2({FACTOR:g}) − |log2(mean RVs per run / {DOZEN:g})|, "
                  f"and spread: the share of runs with RVs for all three actions − {SPREAD:g}",
        samples=(np.column_stack([n_rv, all_three]),),
        fn=lambda r: margins((dozen_margin(r[:, 0].mean()), ">=", 0.0), (r[:, 1].mean(), ">=", SPREAD)))
    claim = Claim(CLAIMS[0], "about a dozen RVs spread over all three actions (12 = 3 + 5 + 4)",
                  f"mean {n_rv.mean():.1f} RVs = {per_action} per action; all three actions in {all_three.mean():.0%} "
                  "of runs", evidence=evidence,
                  note=f"RVs per run: {', '.join(f'{v:.0f}' for v in n_rv)}; {int(all_three.sum())} of "
                       f"{len(all_three)} runs have RVs for all three actions")
    counts = " + ".join(f"{data[f'n_rv_action_{k}'].mean():.0f}" for k in range(3))
    notes = (f"The final target FA has {n_rv.mean():.0f} RVs on average ({counts} over the three actions; "
             f"{n_rv.min():.0f}–{n_rv.max():.0f} per run; every action has RVs in {all_three.mean():.0%} of the runs), "
             f"against the dissertation's {DOZEN:g} ({' + '.join(f'{n:g}' for n in PAPER_PER_ACTION)}). Under the "
             "primary reading the accumulated snapshot memory is transferred to every minibatch RVM as initial bases "
             "and training data, and the RVM keeps many of them; fig-4.3's `transfer_latest` reading (the latest "
             "RVM's RVs only) shows in fig-4.3's report how many RVs the FA ends with then.")
    return Rendered(figure=fig, data=pd.DataFrame(data), claims=[claim], notes=notes)
