"""The Q surface of a trained mountain-car RVM-RL agent on a state grid (fig-4.8, fig-4.9).

The job evaluates the final target FA of fig-4.3's RVM-RL run (same seed and profile) on a
``grid`` × ``grid`` lattice of (position, velocity) for every action and logs it with the
relevance vectors (the snapshot bases) and their weights.
"""

from __future__ import annotations

import numpy as np

from experiments._trained import trained_agent


def run(cfg, run) -> None:
    model, inputs, q_values, source = trained_agent(cfg)
    (x_lo, v_lo, _), (x_hi, v_hi, _) = inputs.bounds
    positions = np.linspace(x_lo, x_hi, int(cfg.grid))
    velocities = np.linspace(v_lo, v_hi, int(cfg.grid))
    P, V = np.meshgrid(positions, velocities)
    Q = q_values(np.column_stack([P.ravel(), V.ravel()])).T.reshape(inputs.n_actions, *P.shape)
    centres = np.asarray(getattr(model, "centres", np.zeros((0, 3))))
    weights = np.asarray(getattr(model, "weights", np.zeros(0)))
    per_action = [int(np.sum(np.isclose(centres[:, -1], a))) for a in inputs.action_values[:, 0]]
    run.set_tag("sbrl.source_run", source)
    run.log_metrics(0, {"n_rv": float(len(weights)), **{f"n_rv_action_{k}": float(n) for k, n in enumerate(per_action)},
                        "actions_with_rvs": float(sum(n > 0 for n in per_action))})
    run.log_npz("qmap", positions=positions, velocities=velocities, Q=Q, centres=centres, weights=weights,
                action_values=inputs.action_values[:, 0])


#: the axis label of a Q value on mountain car: the reward is −1 per step until the goal
Q_LABEL = "Q(s, a): discounted return (reward −1 per step)"
#: the direction of a mountain-car action, by the sign of its force
DIRECTIONS = {-1.0: "left", 0.0: "no action", 1.0: "right"}


def action_name(value: float) -> str:
    """``left (−1)``, ``no action (0)``, ``right (+1)``: the direction and the force."""
    value = float(value)
    force = f"{value:+g}".replace("-", "−") if value else f"{value:g}"
    return f"{DIRECTIONS[float(np.sign(value))]} ({force})"
