"""Greedy mountain-car trajectories from x = −0.3 of the trained agents (Figure 4.4).

For every arm and seed of fig-4.3 the job rolls out the final greedy policy from
(x, ẋ) = (−0.3, 0) for at most 1000 steps and logs position, velocity and actions.
"""

from __future__ import annotations

import numpy as np

from experiments._trained import greedy_actions, trained_agent
from sbrl.agents.common import greedy_evaluation

CLAIMS = ("C-4.4-rvm-fastest",)
LABELS = {"rvm": "RVM-RL", "nn": "NN (fitted Q)", "gptd": "GPTD"}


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

    from sbrl.report import Claim, Rendered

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
    ax_x.set_title(f"fig-4.4: greedy trajectories from x = -0.3 ({runs.profile}; first seed of each arm)")
    fig.tight_layout()
    data = pd.DataFrame(rows)

    if set(LABELS) - set(runs.arms):
        return Rendered(fig, data, [Claim(CLAIMS[0], "", "needs the rvm, nn and gptd arms", None)])
    mean_steps = data.groupby("arm")["steps"].mean()
    pattern = data[data.arm == "rvm"]["left_then_right"].mean()
    fastest = mean_steps.idxmin()
    measured = ("mean steps " + ", ".join(f"{LABELS[a]} {mean_steps[a]:.0f}" for a in LABELS)
                + f"; RVM-RL pushes left then right in {pattern:.0%} of runs")
    claim = Claim(CLAIMS[0], "RVM-RL pushes left first, then right, and reaches the goal fastest", measured,
                  bool(fastest == "rvm" and pattern >= 0.5),
                  note="holds if RVM-RL has the fewest mean steps and the left-then-right pattern in most runs")
    return Rendered(figure=fig, data=data, claims=[claim])
