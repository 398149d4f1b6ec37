"""boRVM-RL on the two-state problem: the buffer size l (Figure 3.2, section 3.3).

SARSA with a buffered online RVM (Algorithm 1) on s ∈ {0, 1}, a ∈ {0, 1} (a = 1 switches the
state; R = 0 if s = a else 1), discount 0.99, ε-greedy 1 → 0.01 over the run. The optimal
policy is a = 1 − s (switch out of 0, stay in 1) and earns 1 per step. Arms: l ∈ {0, 1, 2,
4, 10}; 10 runs each. Curves: mean reward per step of each learning episode (mean of the
runs with a 95% bootstrap band), the greedy policy's optimality, and the number of RVs.

Criteria (stated in the claims): an arm **settles** when the mean over runs of its last-W
episodes' reward (W = the last fifth of the run, at most 50) is within 5% of the optimum 1
and the std of the per-run late means across runs is at most 0.05; it **converges to the
optimal policy** when it settles and the greedy policy at the end is optimal in both states
in every run.
"""

from __future__ import annotations

import numpy as np

from experiments._online import late_stats, late_window, plot_mean_std, run_online_job, tidy_data

CLAIMS = ("C-3.2-no-buffer-unstable", "C-3.2-buffer-converges")
ARMS = ("l0", "l1", "l2", "l4", "l10")
OPTIMAL = 1.0       # reward per step of the optimal policy
WITHIN = 0.05       # "settles": late mean within 5% of the optimum ...
ACROSS = 0.05       # ... and the late means of the runs differ by at most this (std)
#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = "the 50 paper runs (5 arms × 10 seeds) of 2026-12-12 whose report was committed in 3b4ed88"
PAPER_NOTES = (
    "- β from the stored samples only against β pooled over every forgotten residual (`fa.beta_memory=null`, "
    "the regression default): with the pooled β this figure's earlier paper-scale run (commit 7b862cf) had "
    "l = 4 optimal in 10/10 runs and l = 0 in 4/10. The stored-only estimate rests on the l + #RV stored "
    "samples, few with a small buffer, and is noisier.")

run = run_online_job


def buffer_of(arm: str) -> int:
    return int(arm[1:])


def arm_stats(curves, policy_curves):
    stats = {}
    for arm, (steps, values) in curves.items():
        w = late_window(values.shape[1])
        s = late_stats(values, w)
        s["window"] = w
        s["settles"] = bool(s["mean"] >= (1 - WITHIN) * OPTIMAL and s["across"] <= ACROSS)
        if arm in policy_curves:
            final = policy_curves[arm][1][:, -1]
            s["optimal_runs"] = int(np.sum(final >= 1.0))
        else:
            s["optimal_runs"] = 0
        stats[arm] = s
    return stats


def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import PaperNotes, Rendered, curves_by_arm, plot_band

    history = runs.metric_history(["reward", "n_rv", "optimal_fraction"])
    arms = sorted((a for a in runs.arms if a in ARMS), key=buffer_of)
    curves = {a: c for a, c in curves_by_arm(history[history.step > 0], "reward").items() if a in arms}
    policy = {a: c for a, c in curves_by_arm(history[history.step > 0], "optimal_fraction").items() if a in arms}
    n_rv = {a: c for a, c in curves_by_arm(history[history.step > 0], "n_rv").items() if a in arms}

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.6), gridspec_kw={"width_ratios": [2, 1.2, 1.2]})
    ax = axes[0]
    for arm in arms:
        plot_band(ax, *curves[arm], label=f"l = {buffer_of(arm)}")
    ax.axhline(OPTIMAL, color="k", linestyle=":", linewidth=0.8, label="optimal")
    ax.set_xlabel("episode")
    ax.set_ylabel("mean reward per step (learning episode)")
    ax.set_title(f"fig-3.2: boRVM-RL, two-state ({runs.profile}, {len(runs)} runs; 95% band)")
    ax.legend(fontsize=8)
    ax = axes[1]
    for arm in arms:
        steps, values = policy[arm]
        ax.plot(steps, (values >= 1.0).mean(axis=0), label=f"l = {buffer_of(arm)}")
    ax.set_xlabel("episode")
    ax.set_ylabel("fraction of runs with the optimal greedy policy")
    ax.set_ylim(-0.05, 1.05)
    ax = axes[2]
    for arm in arms:
        plot_mean_std(ax, *n_rv[arm], label=f"l = {buffer_of(arm)}")
    ax.set_xlabel("episode")
    ax.set_ylabel("number of RVs (mean ± std)")
    ax.legend(fontsize=8)
    fig.tight_layout()

    stats = arm_stats(curves, policy)
    return Rendered(figure=fig, data=tidy_data(history), claims=_claims(stats), notes=_notes(stats, runs),
                    paper_notes=PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS))


def _fmt(arm, s):
    return (f"l={buffer_of(arm)}: {s['mean']:.3f} ± {s['across']:.3f} "
            f"(optimal policy {s['optimal_runs']}/{s['runs']})")


def _claims(stats):
    from sbrl.report import Claim

    w = next(iter(stats.values()))["window"] if stats else 0
    rule = (f"settles = mean over runs of the last {w} episodes' reward per step >= {1 - WITHIN:.2f} "
            f"and across-run std <= {ACROSS}")
    claims = []
    if "l0" in stats:
        s = stats["l0"]
        note = rule + f"; l = 0 late within-run std {s['within']:.3f}, worst run {s['min_run']:.3f}"
        if s["settles"]:
            note += "; fails: the l = 0 runs settle as well as the buffered ones"
        claims.append(Claim("C-3.2-no-buffer-unstable", "l = 0 does not settle at the optimal reward",
                            _fmt("l0", s), not s["settles"], note=note))
    else:
        claims.append(Claim("C-3.2-no-buffer-unstable", "l = 0 does not settle at the optimal reward",
                            "needs the l0 arm", None))
    big = [a for a in stats if buffer_of(a) >= 4]
    if big:
        ok = all(stats[a]["settles"] and stats[a]["optimal_runs"] == stats[a]["runs"] for a in big)
        note = rule + "; converges = settles and the final greedy policy is a = 1 - s in every run"
        if not ok:
            bad = [a for a in big if not (stats[a]["settles"] and stats[a]["optimal_runs"] == stats[a]["runs"])]
            note += f"; fails for {', '.join(bad)}"
        claims.append(Claim("C-3.2-buffer-converges", "l >= 4 converges to the optimal policy (1 per step), low variance",
                            "; ".join(_fmt(a, stats[a]) for a in sorted(big, key=buffer_of)), ok, note=note))
    else:
        claims.append(Claim("C-3.2-buffer-converges", "l >= 4 converges to the optimal policy", "needs l4 or l10", None))
    return claims


def _notes(stats, runs):
    rows = ["## Per arm (late window)", "", "| l | late reward (mean ± across-run std) | within-run std | "
            "worst run | optimal greedy policy at the end |", "|---|---|---|---|---|"]
    for arm in sorted(stats, key=buffer_of):
        s = stats[arm]
        rows.append(f"| {buffer_of(arm)} | {s['mean']:.3f} ± {s['across']:.3f} | {s['within']:.3f} | "
                    f"{s['min_run']:.3f} | {s['optimal_runs']}/{s['runs']} |")
    episodes, steps = runs.param("agent.n_episodes"), runs.param("agent.steps_per_episode")
    try:
        samples = f" ({int(episodes) * int(steps)} samples)"
    except ValueError:
        samples = ""
    rows += ["", "## Protocol and choices", "",
             f"- Algorithm 1 with SARSA targets y = r + {runs.param('agent.discount')} Q(s', a'); before every "
             "update the stored RV and buffer targets are refreshed to the current Q (t_RV = Q(X_RV)).",
             f"- Not given by the dissertation, chosen here: {episodes} episodes of {steps} steps{samples} per run, "
             f"start state uniform at every episode, ε-greedy {runs.param('exploration.start')} → "
             f"{runs.param('exploration.end')} decayed once per episode (as fig-3.3), RBF γ_k = "
             f"{runs.param('fa.gamma')} on (s, a) standardised by the bounds (sbrl.kernels; pilot in "
             "conf/arm/fig_3_2/l0.yaml).",
             f"- β re-estimated at every update from the stored samples only (RVs and buffer; `fa.beta_memory="
             f"{runs.param('fa.beta_memory')}`, the orvm_rl default of every chapter-3 RL figure, chosen on the "
             "chain: fig-3.3 notes).",
             "- Greedy policy: argmax_a Q(s, a) evaluated exactly from both states every episode.",
             "- The dissertation's optimal policy is a = 1 − s: switch out of state 0, stay in state 1.",
             "- The dissertation sees convergence from l = 4 on; the table above shows where ours starts."]
    return "\n".join(rows)
