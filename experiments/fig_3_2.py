"""boRVM-RL on the two-state problem: the buffer size l (Figure 3.2, section 3.3).

SARSA with a buffered online RVM (Algorithm 1) on s ∈ {0, 1}, a ∈ {0, 1} (a = 1 switches the
state; R = 0 if s = a else 1), discount 0.99, ε-greedy 1 → 0.01 over the run. The optimal
policy is a = 1 − s (switch out of 0, stay in 1) and earns 1 per step. Arms: l ∈ {0, 1, 2,
4, 10}; 10 runs each. Curves: mean reward per step of each learning episode (mean of the
runs with a 95% bootstrap band), the greedy policy's optimality, and the number of RVs.

Criteria (the statistics of the claims): a run's **late reward** is the mean reward per step
of its last W learning episodes (W = the last fifth of the run, at most 50). An arm
**settles** when the mean of its runs' late rewards is within 5% of the optimum 1 and their
std across runs is at most 0.05; :func:`settle_margin` is the smaller of the two margins,
>= 0 when it settles. An arm **converges to the optimal policy** when it settles on the
runs' late rewards capped by their final greedy policy's reward (exact, from both states):
a run that ends on a suboptimal greedy policy (<= 0.5 per step) counts with that.
"""

from __future__ import annotations

import numpy as np

from sbrl.report.verdicts import margins

from experiments._online import late_stats, late_window, plot_mean_std, run_online_job, tidy_data

CLAIMS = ("C-3.2-no-buffer-unstable", "C-3.2-buffer-converges")
ARMS = ("l0", "l1", "l2", "l4", "l10")
OPTIMAL = 1.0       # reward per step of the optimal policy
PAPER_CONVERGES_FROM = 4  # the smallest buffer the text sees converge "to optimal policy with low variance" (§3.3, p. 43)
# "converges to optimal policy with low variance" (p. 43) has no number; ours: an arm settles
# when its runs' late mean reward is within WITHIN of the optimum ...
WITHIN = 0.05
# ... and the runs' late means differ by at most ACROSS (their std across runs)
ACROSS = 0.05
#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = ("the 200 paper runs (5 arms × 10 seeds × 4 readings) of 2026-12-15 at commit 727c4a0, and 100 "
                    "runs of the primary reading with seeds 10-29")
PAPER_NOTES = """\
- **l = 4 converges in 8 of 10 runs under the primary reading** (β from the stored samples):
  the settle margin's interval reaches just above 0, so C-3.2-buffer-converges is
  inconclusive at 10 seeds; l = 10 is optimal in 10/10. With 20 extra seeds the claim fails
  clearly: l = 4 ends optimal in 20 of 30 runs (l = 10: 30 of 30). With β pooled over every
  sample seen (`beta_pooled`) l = 4 is optimal in 10/10 and the claim holds. The stored-only
  estimate rests on the l + #RV stored samples, few with a small buffer, and is noisier.
- **The guard and the iteration bound change nothing here** (`guard_loose`,
  `iterations_1000` give the primary numbers exactly): two states and two actions have no
  near-duplicate columns, and the per-sample fits converge within 100 iterations.
- l = 0 never settles under any reading (C-3.2-no-buffer-unstable holds)."""

run = run_online_job


def buffer_of(arm: str) -> int:
    return int(arm[1:])


def settle_margin(late: np.ndarray) -> float:
    """How far an arm is from settling, from its runs' late rewards ``late`` (one per run): the
    smaller of mean − (1 − WITHIN)·optimum and ACROSS − std across runs; >= 0 when it settles."""
    return margins((late.mean(), ">=", (1 - WITHIN) * OPTIMAL), (late.std(), "<=", ACROSS))


def arm_stats(curves, policy_curves, greedy_curves):
    """Per arm: :func:`late_stats` of the learning reward over the late window, ``late`` (each
    run's late reward), ``capped`` (the same capped by the run's final greedy reward) and
    ``optimal_runs`` (runs whose final greedy policy is optimal in both states)."""
    stats = {}
    for arm, (steps, values) in curves.items():
        w = late_window(values.shape[1])
        s = late_stats(values, w)
        s["window"] = w
        s["late"] = values[:, -w:].mean(axis=1)
        s["capped"] = np.minimum(s["late"], greedy_curves[arm][1][:, -1]) if arm in greedy_curves else None
        s["optimal_runs"] = int(np.sum(policy_curves[arm][1][:, -1] >= 1.0)) if arm in policy_curves else 0
        stats[arm] = s
    return stats


def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import PaperNotes, Rendered, curves_by_arm, plot_band

    history = runs.metric_history(["reward", "n_rv", "optimal_fraction", "greedy_reward"])
    arms = sorted((a for a in runs.arms if a in ARMS), key=buffer_of)
    curves = {a: c for a, c in curves_by_arm(history[history.step > 0], "reward").items() if a in arms}
    policy = {a: c for a, c in curves_by_arm(history[history.step > 0], "optimal_fraction").items() if a in arms}
    n_rv = {a: c for a, c in curves_by_arm(history[history.step > 0], "n_rv").items() if a in arms}
    greedy = {a: c for a, c in curves_by_arm(history[history.step > 0], "greedy_reward").items() if a in arms}

    # the learning curves across the top, the greedy policies and the RVs below: readable at a
    # page's width
    fig = plt.figure(figsize=(10, 7))
    layout = fig.add_gridspec(2, 2)
    axes = [fig.add_subplot(layout[0, :]), fig.add_subplot(layout[1, 0]), fig.add_subplot(layout[1, 1])]
    ax = axes[0]
    for arm in arms:
        plot_band(ax, *curves[arm], label=f"l = {buffer_of(arm)}")
    ax.axhline(OPTIMAL, color="k", linestyle=":", linewidth=0.8, label="optimal")
    ax.set_ylabel("mean reward per step", fontsize=9)
    ax.set_title(f"(a) learning episodes ({runs.profile}, {len(runs)} runs; mean, 95% band)", fontsize=9)
    ax.legend(fontsize=8, ncol=2)
    ax = axes[1]
    for arm in arms:
        steps, values = policy[arm]
        ax.plot(steps, (values >= 1.0).mean(axis=0), label=f"l = {buffer_of(arm)}")  # every state optimal
    ax.set_title("(b) runs whose greedy policy is optimal", fontsize=9)
    ax.set_ylabel("share of runs", fontsize=9)
    ax.set_ylim(-0.05, 1.05)
    ax = axes[2]
    for arm in arms:
        plot_mean_std(ax, *n_rv[arm], label=f"l = {buffer_of(arm)}")
    ax.set_title("(c) relevance vectors", fontsize=9)
    ax.set_ylabel("number of RVs (mean ± std)", fontsize=9)
    ax.legend(fontsize=8)
    for ax in axes:
        ax.set_xlabel("episode", fontsize=9)
        ax.tick_params(labelsize=8)
    fig.suptitle("fig-3.2: boRVM-RL on the two-state problem, by buffer size l", fontsize=10)
    fig.tight_layout()

    stats = arm_stats(curves, policy, greedy)
    return Rendered(figure=fig, data=tidy_data(history), claims=_claims(stats), notes=_notes(stats, runs),
                    paper_notes=PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS, commits=("727c4a0",)))


def _fmt(arm, s):
    return (f"l={buffer_of(arm)}: {s['mean']:.3f} ± {s['across']:.3f} "
            f"(optimal policy {s['optimal_runs']}/{s['runs']})")


def _claims(stats):
    from sbrl.report import Claim, Evidence, counted

    w = next(iter(stats.values()))["window"] if stats else 0
    settle = (f"settle margin min(mean − {(1 - WITHIN) * OPTIMAL:.2f}, {ACROSS} − std) over runs of the late "
              f"reward (reward per step, mean over a run's last {counted(w, 'learning episode')})")
    claims = []
    if "l0" in stats:
        s = stats["l0"]
        # "not good enough for stable learning" (p. 43): l = 0 does not settle, its settle
        # margin is negative (threshold < 0 in CATALOGUE.md)
        evidence = Evidence(statistic=f"l = 0: {settle}",
                            samples=(s["late"],), fn=settle_margin)
        claims.append(Claim("C-3.2-no-buffer-unstable", "l = 0 does not settle at the optimal reward",
                            _fmt("l0", s), evidence=evidence,
                            note=f"l = 0 late within-run std {s['within']:.3f}, worst run {s['min_run']:.3f}"))
    else:
        claims.append(Claim("C-3.2-no-buffer-unstable", "l = 0 does not settle at the optimal reward",
                            "needs the l0 arm"))
    big = [a for a in ARMS if buffer_of(a) >= 4]  # l = 4 and 10, the figure's sizes from 4 up
    statement = "l >= 4 converges to the optimal policy (1 per step), low variance"
    if not all(a in stats for a in big):
        claims.append(Claim("C-3.2-buffer-converges", statement, "needs the l4 and l10 arms"))
        return claims
    measured = "; ".join(_fmt(a, stats[a]) for a in big)
    if all(stats[a]["capped"] is not None for a in big):
        # "converges to optimal policy with low variance" (p. 43): every l >= 4 settles on
        # its runs' late rewards capped by their final greedy reward, so that a run ending on
        # a suboptimal policy (<= 0.5 per step) breaks it (threshold >= 0 in CATALOGUE.md)
        evidence = Evidence(
            statistic=(f"smallest over l = {', '.join(str(buffer_of(a)) for a in big)} of the {settle}, each run's "
                       "capped by its final greedy policy's reward per step"),
            samples=tuple(stats[a]["capped"] for a in big),
            fn=lambda *arms: min(settle_margin(a) for a in arms))
        unsettled = [f"l = {buffer_of(a)}" for a in big if settle_margin(stats[a]["capped"]) < 0]
        note = "optimal policy = the final greedy policy is a = 1 - s in both states"
        if unsettled:
            note += f"; negative settle margin: {', '.join(unsettled)}"
        claims.append(Claim("C-3.2-buffer-converges", statement, measured, note=note, evidence=evidence))
    else:
        claims.append(Claim("C-3.2-buffer-converges", statement, measured,
                            note="undecided: the runs logged no greedy_reward (run them again)"))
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
             "- The dissertation's optimal policy switches out of the unrewarded state and stays in the rewarded "
             "one.",
             f"- The dissertation sees convergence from l = {PAPER_CONVERGES_FROM} on; the table above shows where "
             "ours starts."]
    return "\n".join(rows)
