"""Greedy mountain-car trajectories from x = −0.3 of the trained agents (Figure 4.4).

For every arm and seed of fig-4.3 the job rolls out the final greedy policy from
(x, ẋ) = (−0.3, 0) for at most 1000 steps and logs position, velocity and actions.

C-4.4-rvm-fastest has two parts, both read over seeds: RVM-RL's mean steps to the goal are
the fewest of the three arms, and its trajectory pushes left first, then right, in more
than half of its runs ("consistently", :data:`MOST`).
"""

from __future__ import annotations

import numpy as np

from experiments._trained import greedy_actions, trained_agent
from sbrl.agents.common import greedy_evaluation

CLAIMS = ("C-4.4-rvm-fastest",)
#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = "the 30 paper runs of 2026-12-16 on fig-4.3's primary-reading agents (commit c7b0cee)"
PAPER_NOTES = """\
- **RVM-RL's greedy car is not the fastest from x = −0.3**: 309 steps on average against
  neural fitted Q's 81 (GPTD 745); none of the 10 RVM-RL agents is faster than NN's mean.
  8 of 10 push left first and then right, as the dissertation describes; 3 of them take
  82-84 steps, as NN, 5 need 151-221 (an extra swing), and two never reach the goal within
  1000 steps, which sets the mean. NN's agents take 78-97 steps in every run. These agents
  are this machine's re-run of fig-4.3 (its RVM-RL ends at more steps than the earlier
  machine's, see fig-4.3's notes on determinism); the verdict was the same on both.
"""
LABELS = {"rvm": "RVM-RL", "nn": "NN (fitted Q)", "gptd": "GPTD"}
#: "consistently applies the −1 action … then … +1" (§4.2.1, p. 58), read over seeds: the
#: left-then-right pattern in more than this share of RVM-RL's runs
MOST = 0.5


def run(cfg, run) -> None:
    _, inputs, q_values, source = trained_agent(cfg)
    start = np.asarray(cfg.start_state, dtype=float)[None]
    result = greedy_evaluation(cfg.env, q_values, start, int(cfg.max_steps), record=True)
    path = result["trajectories"][0]
    actions = inputs.action_values[greedy_actions(q_values, path[:-1]), 0]
    steps, reached = int(result["steps"][0]), bool(result["steps"][0] < cfg.max_steps or path[-1, 0] >= 0.5)
    first = float(actions[0]) if len(actions) else 0.0
    # "left first, then right": the first non-zero action is −1 and a +1 follows later
    moves = actions[actions != 0]
    left_then_right = bool(len(moves) and moves[0] < 0 and np.any(moves > 0))
    run.set_tag("sbrl.source_run", source)
    run.log_metrics(0, {"steps": steps, "reached": float(reached), "first_action": first,
                        "left_then_right": float(left_then_right), "max_velocity": float(path[:, 1].max())})
    run.log_npz("trajectory", states=path, actions=actions)


def report(runs):
    import matplotlib.pyplot as plt
    import pandas as pd

    from sbrl.report import Claim, Evidence, PaperNotes, Rendered
    from sbrl.report.verdicts import margins

    fig, (ax_x, ax_v) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    rows = []
    for arm in [a for a in LABELS if a in runs.arms]:
        frame = runs.of_arm(arm)
        for i, r in enumerate(frame.to_dict("records")):
            if i == 0:
                traj = runs.npz(r["run_id"], "trajectory")
                t = np.arange(len(traj["states"]))
                line, = ax_x.plot(t, traj["states"][:, 0], label=f"{LABELS[arm]} (seed {r['seed']})")
                ax_v.plot(t, traj["states"][:, 1], color=line.get_color())
            rows.append({"arm": arm, "seed": r["seed"], "steps": r["metrics.steps"],
                         "left_then_right": r["metrics.left_then_right"]})
    ax_x.axhline(0.5, color="k", linestyle=":", linewidth=1)
    ax_x.set_ylabel("position x")
    ax_v.set_ylabel("velocity ẋ")
    ax_v.set_xlabel("time step")
    ax_x.legend()
    ax_x.set_title(f"fig-4.4: greedy trajectories from x = -0.3 ({runs.label}; first seed of each arm)")
    fig.tight_layout()
    data = pd.DataFrame(rows)

    if set(LABELS) - set(runs.arms):
        return Rendered(fig, data, [Claim(CLAIMS[0], "", "needs the rvm, nn and gptd arms")])
    steps = {a: data[data.arm == a]["steps"].to_numpy(float) for a in LABELS}  # per run
    pattern = data[data.arm == "rvm"]["left_then_right"].to_numpy(float)     # per RVM-RL run: 0/1
    horizon = float(runs.param("max_steps", default="1000"))
    measured = ("mean steps " + ", ".join(f"{LABELS[a]} {steps[a].mean():.0f}" for a in LABELS)
                + f"; RVM-RL pushes left then right in {pattern.mean():.0%} of runs")
    # two conditions in comparable units: the step margin as a share of the horizon, the
    # pattern's share of runs above MOST; the smaller margin decides (> 0: both hold).
    # RVM-RL's steps and its pattern are one row per run of its stratum (resampled together).
    evidence = Evidence(
        statistic=f"the smaller margin of fastest: (min(NN, GPTD) − RVM-RL mean steps to the goal) / {horizon:g} "
                  f"steps, and left then right: the share of RVM-RL runs with the pattern − {MOST:g}",
        samples=(np.column_stack([steps["rvm"], pattern]), steps["nn"], steps["gptd"]),
        fn=lambda rvm, nn, gptd: margins(((min(nn.mean(), gptd.mean()) - rvm[:, 0].mean()) / horizon, ">", 0.0),
                                         (rvm[:, 1].mean(), ">", MOST)))
    fewer = int((steps["rvm"] < min(steps["nn"].mean(), steps["gptd"].mean())).sum())
    claim = Claim(CLAIMS[0], "RVM-RL pushes left first, then right, and reaches the goal fastest", measured,
                  evidence=evidence,
                  note=f"RVM-RL runs with fewer steps than the better other arm's mean: {fewer} of {len(pattern)}; "
                       f"with the left-then-right pattern: {int(pattern.sum())} of {len(pattern)}")
    return Rendered(figure=fig, data=data, claims=[claim], paper_notes=PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS))
