"""Snapshots over the Q surface: Q contours per action with the RVs (Figure 4.8).

The dissertation's trained mountain-car agent keeps 12 RVs: 3, 5 and 4 for the actions −1,
0 and +1. We count the bases of every seed's final target FA and how they spread over the
actions; "about a dozen" is read as a mean within a factor of two of 12 (6 to 24).
"""

from __future__ import annotations

import numpy as np

from experiments._qmap import run  # noqa: F401  (the job: Q on a grid from fig-4.3's agent)

CLAIMS = ("C-4.8-few-snapshots",)
ACTION_NAMES = {-1.0: "left (-1)", 0.0: "no action (0)", 1.0: "right (+1)"}


def report(runs):
    import matplotlib.pyplot as plt
    import pandas as pd

    from sbrl.report import Claim, Rendered

    first = runs.frame.iloc[0]
    q = runs.npz(first.run_id, "qmap")
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.6), sharey=True)
    for k, ax in enumerate(axes):
        a = float(q["action_values"][k])
        cs = ax.contourf(q["positions"], q["velocities"], q["Q"][k], levels=20, cmap="viridis")
        fig.colorbar(cs, ax=ax)
        mine = np.isclose(q["centres"][:, -1], a) if len(q["centres"]) else np.zeros(0, bool)
        ax.scatter(q["centres"][mine, 0], q["centres"][mine, 1], color="white", edgecolor="k", s=45)
        ax.set_title(f"({'abc'[k]}) {ACTION_NAMES.get(a, a)}: {int(mine.sum())} RVs")
        ax.set_xlabel("position")
    axes[0].set_ylabel("velocity")
    fig.suptitle(f"fig-4.8: Q(s, a) of RVM-RL on mountain car with its RVs (seed {first.seed}, {runs.profile})")
    fig.tight_layout()

    cols = [c for c in runs.frame.columns if c.startswith("metrics.n_rv")] + ["metrics.actions_with_rvs"]
    data = runs.frame[["seed", *cols]].rename(columns=lambda c: c.replace("metrics.", ""))
    mean_rv = float(data["n_rv"].mean())
    spread = float((data["actions_with_rvs"] == 3).mean())
    per_action = " + ".join(f"{data[f'n_rv_action_{k}'].mean():.1f}" for k in range(3))
    claim = Claim(CLAIMS[0], "about a dozen RVs spread over all three actions (12 = 3 + 5 + 4)",
                  f"mean {mean_rv:.1f} RVs = {per_action} per action; all three actions in {spread:.0%} of runs",
                  bool(6 <= mean_rv <= 24 and spread >= 0.5),
                  note="holds if the mean count is 6-24 and most runs have RVs for every action")
    return Rendered(figure=fig, data=pd.DataFrame(data), claims=[claim])
