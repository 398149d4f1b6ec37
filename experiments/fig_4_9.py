"""The greedy policy of the trained mountain-car RVM-RL agent over the state space (Figure 4.9).

The dissertation describes it: push right when moving down the left hill with high
positive velocity, no action in the low-velocity middle, push left at negative velocity.
We check no claim for it (the text states none that can be measured); the report shows the map of every seed's agent and
the share of the state grid each action governs.
"""

from __future__ import annotations

import numpy as np

from experiments import _qmap
from experiments._qmap import run  # noqa: F401  (the job: Q on a grid from fig-4.3's agent)

CLAIMS = ()


def report(runs):
    import matplotlib.pyplot as plt
    import pandas as pd
    from matplotlib.colors import ListedColormap

    from sbrl.report import Rendered

    records = runs.frame.sort_values("seed").to_dict("records")
    n = len(records)
    ncols = min(5, n)
    nrows = -(-n // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(1.8 * ncols + 1.4, 1.75 * nrows + 0.9), sharex=True,
                             sharey=True, squeeze=False, layout="constrained")
    rows, actions, mesh = [], None, None
    for ax, r in zip(axes.flat, records):
        q = runs.npz(r["run_id"], "qmap")
        actions = q["action_values"]
        greedy = q["Q"].argmax(axis=0)
        shares = np.bincount(greedy.ravel(), minlength=len(actions)) / greedy.size
        rows.append({"seed": r["seed"], **{f"share_action_{a:g}": s for a, s in zip(actions, shares)}})
        colors = ListedColormap(["tab:red", "lightgrey", "tab:blue"][:len(actions)])
        mesh = ax.pcolormesh(q["positions"], q["velocities"], greedy, cmap=colors, vmin=-0.5,
                             vmax=len(actions) - 0.5)
        ax.set_title(f"seed {r['seed']}", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes.flat[n:]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("position", fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel("velocity", fontsize=8)
    bar = fig.colorbar(mesh, ax=list(axes.flat), ticks=range(len(actions)), fraction=0.04, pad=0.02)
    bar.ax.set_yticklabels([_qmap.action_name(a) for a in actions], fontsize=8)
    bar.set_label("greedy action (force)", fontsize=8)
    fig.suptitle(f"fig-4.9: the greedy action of RVM-RL's final Q on mountain car, every seed ({runs.label})",
                 fontsize=10)
    data = pd.DataFrame(rows)
    return Rendered(figure=fig, data=data, claims=[], notes=share_notes(data, actions))


def share_notes(data, actions) -> str:
    """The share of the state grid each action governs: mean over the seeds and its range."""
    if data.empty:
        return ""
    parts = []
    for a in actions:
        share = data[f"share_action_{a:g}"]
        parts.append(f"{_qmap.action_name(a)} {share.mean():.0%} (seeds {share.min():.0%}–{share.max():.0%})")
    return (f"Share of the state grid where each action is greedy, mean over the {len(data)} seeds: "
            + ", ".join(parts) + ".")
