"""A greedy 1000-step pole-balancing trajectory of the trained RVM-RL agent (Figure 4.7).

For every seed of fig-4.6's RVM-RL arm the job rolls out the final greedy policy for 1000
steps from the first of fig-4.6's evaluation start states (near upright) and logs the cart
position and pole angle. "Centred and upright" is read as |x| < 1.2 m (half the track) and
|θ − π| < π/3 (the rewarded band) at every step. The claim is decided by the share of seeds
whose trajectory stays so (its threshold in CATALOGUE.md: at least 0.8).
"""

from __future__ import annotations

import numpy as np

from experiments._trained import greedy_actions, trained_agent
from sbrl import tracking
from sbrl.agents.common import greedy_evaluation

CLAIMS = ("C-4.7-centred-upright",)
CENTRE, UPRIGHT = 1.2, np.pi / 3
#: the rewarded band's half-width as a fraction of π (for the notes: π/3)
UPRIGHT_SHARE = UPRIGHT / np.pi


def run(cfg, run) -> None:
    _, inputs, q_values, source = trained_agent(cfg)
    start = tracking.download_npz(source, "evaluation")["start_states"][:1]
    result = greedy_evaluation(cfg.env, q_values, start, int(cfg.max_steps), record=True)
    path = result["trajectories"][0]
    x, theta = path[:, 0], path[:, 2]
    run.set_tag("sbrl.source_run", source)
    run.log_metrics(0, {"max_abs_x": float(np.abs(x).max()), "max_abs_angle_error": float(np.abs(theta - np.pi).max()),
                        "mean_reward": float(result["mean_reward"][0]),
                        "centred_upright": float(np.abs(x).max() < CENTRE and np.abs(theta - np.pi).max() < UPRIGHT)})
    run.log_npz("trajectory", states=path, actions=inputs.action_values[greedy_actions(q_values, path[:-1]), 0])


def report(runs):
    import matplotlib.pyplot as plt
    import pandas as pd

    from sbrl.report import Claim, Evidence, Rendered

    first = runs.frame.iloc[0]
    states = runs.npz(first.run_id, "trajectory")["states"]
    t = np.arange(len(states))
    fig, (ax_x, ax_t) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    ax_x.plot(t, states[:, 0])
    ax_x.axhspan(-CENTRE, CENTRE, color="tab:green", alpha=0.08)
    ax_x.set_ylabel("cart position x (m)")
    ax_x.set_ylim(-2.5, 2.5)
    ax_t.plot(t, states[:, 2])
    ax_t.axhline(np.pi, color="k", linestyle=":", linewidth=1)
    ax_t.axhspan(np.pi - UPRIGHT, np.pi + UPRIGHT, color="tab:green", alpha=0.08)
    ax_t.set_ylabel("pole angle θ (rad, π = upright)")
    ax_t.set_xlabel("time step")
    ax_x.set_title(f"fig-4.7: greedy RVM-RL pole balancing, seed {first.seed} ({runs.profile})")
    fig.tight_layout()
    data = runs.frame[["seed", "metrics.max_abs_x", "metrics.max_abs_angle_error", "metrics.mean_reward",
                       "metrics.centred_upright"]].rename(columns=lambda c: c.replace("metrics.", ""))
    centred = data["centred_upright"].to_numpy(float)  # per run: 1 if centred and upright throughout
    steps = runs.param("max_steps")
    # "stay center and upright" (§4.2.2, p. 61) for the whole trajectory, read
    # over seeds: the share of runs whose trajectory does (threshold: most of them, >= 0.8)
    claim = Claim(CLAIMS[0], "the cart stays near the centre and θ near π for the whole run",
                  f"{centred.mean():.0%} of {len(data)} runs; max |x| median {data['max_abs_x'].median():.2f} m, "
                  f"max |θ-π| median {data['max_abs_angle_error'].median():.2f} rad",
                  evidence=Evidence(statistic=f"the share of runs with |x| < {CENTRE:g} m and |θ-π| < "
                                              f"π/{1 / UPRIGHT_SHARE:g} at all "
                                              f"{steps} steps", samples=(centred,), fn=lambda c: c.mean()),
                  note=f"runs centred and upright throughout: {int(centred.sum())} of {len(centred)}")
    fell = int((data["max_abs_angle_error"] >= UPRIGHT).sum())
    band = f"|θ-π| ≥ π/{1 / UPRIGHT_SHARE:g}"
    notes = (f"These {len(data)} trajectories are those of the final agents of fig-4.6's RVM-RL runs of the same "
             f"profile ({runs.profile}), {steps} greedy steps each (how those agents learned: fig-4.6's report). "
             f"The pole leaves the rewarded band ({band}) in {fell} of them and {int(centred.sum())} keep the cart "
             f"centred (|x| < {CENTRE:g} m) and the pole upright throughout; in the median run max |θ-π| reaches "
             f"{data['max_abs_angle_error'].median():.2f} rad (π, {np.pi:.2f} rad, is the pole hanging down) and max |x| "
             f"{data['max_abs_x'].median():.2f} m. Over the runs, max |x| ranges {data['max_abs_x'].min():.2f}–"
             f"{data['max_abs_x'].max():.2f} m, max |θ-π| {data['max_abs_angle_error'].min():.2f}–"
             f"{data['max_abs_angle_error'].max():.2f} rad, and the mean reward per step is "
             f"{data['mean_reward'].mean():.3f}.")
    return Rendered(figure=fig, data=pd.DataFrame(data), claims=[claim], notes=notes,
                    caption=f"A greedy {steps}-step pole-balancing trajectory of the trained RVM-RL agent (Figure 4.7).")
