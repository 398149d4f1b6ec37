"""boRVM-RL on discrete chains of growing size (Figure 3.3, section 3.3).

SARSA with a buffered online RVM (l = 10, Algorithm 1) on the chain s ∈ {−b, …, b},
a ∈ {−1, 0, 1}, reward 1 inside (−b/10, b/10); 500 episodes of 500 steps, ε-greedy 1 → 0.01,
discount 0.99, 10 runs per size. Sizes 11, 21, 41, 101 states stand for the dissertation's
10, 20, 40, 100 (the chain has 2b + 1 states). The chain's ends are absorbing, as the
dissertation's transition equation reads: a start or an exploratory step into an end earns
0 for the rest of the episode, so the best possible mean reward per step from a uniform
start is below 1; every curve is therefore shown relative to that optimum (dynamic
programming over the transition table, logged by each run as ``optimal_reward``).

Criteria (the statistics of the claims): a run's **late greedy reward** is the greedy
policy's reward per step relative to the optimum, averaged over the greedy evaluations of
the last W = 50 episodes. A size **converges to an almost optimal policy** when the mean of
its runs' late greedy rewards is at least the threshold of C-3.3-small-learn in
CATALOGUE.md (90% of the optimum: :func:`almost`). Oscillation is measured as the within-run
std of the learning episodes' reward (relative to the optimum) over the same window.

Kernel width. The dissertation gives none for the chain. Primary reading: a width fixed in
states (γ_k = 30 on inputs scaled as on the 21-state chain, neighbouring states k = 0.41 at
every size; conf/arm/fig_3_3/). The reading ``chain_kernel_relative`` standardises by each
chain's own bounds instead, so the kernel is a fixed fraction of the chain: near tabular on
11 states, broad on 101 (conf/reading/chain_kernel_relative.yaml argues the choice).
"""

from __future__ import annotations

import numpy as np

from experiments._online import (
    final_q_range,
    late_stats,
    late_window,
    logged_constant,
    plot_mean_std,
    q_range_rows,
    run_online_job,
    tidy_data,
)

CLAIMS = ("C-3.3-small-learn", "C-3.3-large-oscillates")
ARMS = ("n11", "n21", "n41", "n101")
PAPER_SIZE = {11: 10, 21: 20, 41: 40, 101: 100}
COLOR = {11: "C0", 21: "C1", 41: "C2", 101: "C3"}
#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = ("the 40 paper runs of the primary reading and the 40 of chain_kernel_relative "
                    "(4 sizes × 10 seeds each) of 2026-12-16, re-run on 2026-12-22 (commit d08cb2c, a fresh "
                    "clone into an empty store) with identical data")
PAPER_NOTES_COMMITS = ("769ffeb", "3340046", "2782f5b", "d08cb2c")
PAPER_NOTES = """\
- **No divergence under the primary reading.** With the kernel width fixed in states
  (neighbouring states k = 0.41 at every size) the final Q stays near the feasible range
  (median max |Q| over runs 98–101 against the bound 1/(1 − γ) = 100), no blow-up.
- **Small chains learn, the claim's margin is thin.** Late greedy reward relative to the DP
  optimum: 0.96 (11 states), 0.92 (21), 0.97 (41); worst runs 0.87, 0.79, 0.86. The claim's
  statistic, the weakest size's mean, is 0.919 [0.866, 0.960] against "almost optimal" ≥ 0.9:
  inconclusive at 10 seeds (the estimate asks for ~81, about 3 h of runs: not run). The
  21-state chain is the weakest (86% of its late evaluations almost optimal).
- **101 states do not converge within 500 episodes.** Greedy 0.83 of the optimum (worst run
  0.72), only 36% of the late evaluations almost optimal, the online reward oscillating
  (within-run std 0.38): the text's "it oscillates" holds. Whether because "not all states
  are explored" was not measured (the runs log no visit counts).
- **Under `chain_kernel_relative` the small chains fail and 101 states diverge.** One γ_k on
  inputs standardised by each chain's own bounds: the 21-state chain is the primary's own
  scaling (its 10 runs are the primary's, number for number: 0.92), but 11 states reach only
  0.70 of the optimum (worst run 0.51, 44% of late evaluations almost optimal; the kernel is
  nearly tabular there: the largest kernel value between two of its RVs is 0.027) and 41 states 0.86 (worst
  0.60): C-3.3-small-learn **fails**, 0.699 [0.621, 0.787]. On 101 states the neighbouring
  columns are nearly collinear (max kernel between two RVs 0.965) and TD diverges in all
  10 runs, at episodes 16–91 (the agent's divergence guard stops learning when a target
  exceeds 10^6 × the largest return; before it existed these runs crashed in the RVM's
  evidence loop at targets of 1e78). C-3.3-large-oscillates "holds" there (0.17 of the
  optimum) but for another reason than the text's: a diverged fit, not an oscillation around
  a good policy. The primary reading stays the one argued from the text (a kernel local in
  states, which "not all states are explored" presumes).
"""

run = run_online_job


def almost() -> float:
    """ "Almost optimal": the share of the optimal reward per step a greedy policy must earn,
    the threshold of C-3.3-small-learn in CATALOGUE.md (>= 0.9)."""
    from sbrl.report.verdicts import threshold_value

    return threshold_value("C-3.3-small-learn")


def size_of(arm: str) -> int:
    return int(arm[1:].split("_")[0])


def _label(arm: str) -> str:
    return f"{size_of(arm)} states (paper: {PAPER_SIZE.get(size_of(arm), '?')})"


def arm_stats(history, arms):
    from sbrl.report import curves_by_arm

    learning = history[history.step > 0]
    online = curves_by_arm(learning, "reward")
    greedy = curves_by_arm(learning, "greedy_reward")
    n_rv = curves_by_arm(learning, "n_rv")
    level = almost()
    stats = {}
    for arm in arms:
        optimal = logged_constant(history[history.arm == arm], "optimal_reward") or 1.0
        steps, values = online[arm]
        w = late_window(values.shape[1])
        s = {"optimal": optimal, "window": w, "online": late_stats(values / optimal, w)}
        g_steps, g_values = greedy[arm]
        late = g_steps > steps[-1] - w
        s["greedy"] = late_stats(g_values[:, late] / optimal, int(late.sum())) if late.any() else None
        # each run's late greedy reward / optimum: the per-run values the claims are decided on
        s["greedy_runs"] = g_values[:, late].mean(axis=1) / optimal if late.any() else None
        # share of the late greedy evaluations (all runs) that are almost optimal: a size that
        # fails with a high share oscillates around the optimum, with a low share it is stuck
        s["share_almost"] = float(np.mean(g_values[:, late] / optimal >= level)) if late.any() else None
        s["converged"] = bool(s["greedy"] is not None and s["greedy"]["mean"] >= level)
        s["late_rv"] = float(n_rv[arm][1][:, -w:].mean())
        stats[arm] = s
    return stats, online, greedy


def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import PaperNotes, Rendered, curves_by_arm, plot_band

    history = runs.metric_history(["reward", "greedy_reward", "n_rv", "optimal_reward"])
    arms = sorted((a for a in runs.arms if a in ARMS), key=size_of)
    stats, online, greedy = arm_stats(history, arms)
    q_range = final_q_range(runs, "q")
    for arm in arms:
        stats[arm]["k_neighbour"] = neighbour_kernel(runs.of_arm(arm))
        stats[arm]["q_range"] = q_range.get(arm)
    n_rv = curves_by_arm(history[history.step > 0], "n_rv")

    claim_arms = arms
    # a 2 x 2 grid (readable at a page's width): the online and greedy rewards, the RVs, and a
    # panel for the legend the three share
    fig, axes = plt.subplots(2, 2, figsize=(8.8, 6.6))
    (ax_online, ax_greedy), (ax_rv, ax_key) = axes
    for arm in claim_arms:
        color = COLOR.get(size_of(arm))
        steps, values = online[arm]
        plot_band(ax_online, steps, values / stats[arm]["optimal"], label=_label(arm), color=color)
        steps, values = greedy[arm]
        plot_band(ax_greedy, steps, values / stats[arm]["optimal"], label=_label(arm), color=color)
        plot_mean_std(ax_rv, *n_rv[arm], label=_label(arm), color=color)
    # a learning episode that starts near the goal earns more than the optimum's expectation
    # from a uniform start: the axes end at the optimum (data.csv has every value)
    ax_online.set_ylim(-0.02, 1.0)
    ax_online.set_title("(a) learning episodes (cut at the optimum)", fontsize=9)
    ax_online.set_ylabel("reward per step / optimum")
    ax_greedy.axhline(almost(), color="k", linestyle=":", linewidth=0.8, label=f"{almost():.0%} of optimum")
    ax_greedy.set_ylim(-0.02, 1.0)
    ax_greedy.set_title("(b) greedy policy", fontsize=9)
    ax_greedy.set_ylabel("reward per step / optimum")
    ax_rv.set_title("(c) relevance vectors", fontsize=9)
    ax_rv.set_ylabel("number of RVs (mean ± std)")
    for ax in (ax_online, ax_greedy, ax_rv):
        ax.set_xlabel("episode")
        ax.tick_params(labelsize=8)
    ax_key.axis("off")
    handles, labels = ax_greedy.get_legend_handles_labels()
    ax_key.legend(handles, labels, loc="upper left", fontsize=9, frameon=False,
                  title="chain (the dissertation's size)", title_fontsize=9)
    k_lines = [f"{size_of(a)} states: {stats[a]['k_neighbour']:.2f}" for a in claim_arms
               if stats[a].get("k_neighbour") is not None]
    if k_lines:
        ax_key.text(0.0, 0.32, "kernel between neighbouring states\n" + "\n".join(k_lines), fontsize=8.5,
                    va="top", transform=ax_key.transAxes)
    fig.suptitle(f"fig-3.3: boRVM-RL (l = {runs.param('fa.buffer_size')}) on chains ({runs.profile}, {len(runs)} runs, "
                 f"reading {runs.reading}; mean, 95% band)", fontsize=10)
    fig.tight_layout()
    return Rendered(figure=fig, data=tidy_data(history), claims=_claims(stats), notes=_notes(stats, runs),
                    paper_notes=PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS,
                                                commits=PAPER_NOTES_COMMITS))


def neighbour_kernel(frame):
    """k between neighbouring states, same action, of the run's RBF on standardised inputs:
    exp(−γ_k (√12 / span)²), the state index standardised by a span of ``fa.bounds`` (the
    primary reading: 20, as on the 21-state chain) or of the chain's own n − 1 states
    (bounds null; sbrl.kernels). None if the runs did not log γ_k and n."""
    import json

    try:
        gamma = float(frame["params.fa.gamma"].iloc[0])
        n = int(float(frame["params.env.kwargs.n_states"].iloc[0]))
        bounds = json.loads(str(frame["params.fa.bounds"].iloc[0])) if "params.fa.bounds" in frame else None
    except (KeyError, IndexError, TypeError, ValueError):
        return None
    span = float(bounds[1][0] - bounds[0][0]) if bounds else float(n - 1)
    return float(np.exp(-gamma * 12.0 / span ** 2))


def _pct(x):
    return "–" if x is None else f"{x:.0%}"


def _fmt(arm, s):
    g = s["greedy"]
    greedy = f"greedy {g['mean']:.2f} (worst run {g['min_run']:.2f})" if g else "no greedy evaluation"
    return f"{size_of(arm)}: {greedy}, online {s['online']['mean']:.2f} ± {s['online']['within']:.2f}"


def _claims(stats):
    from sbrl.report import Claim, Evidence, counted

    w = next(iter(stats.values()))["window"] if stats else 0
    late = (f"late greedy reward = a run's greedy reward per step / DP optimum, mean over the evaluations of "
            f"its last {counted(w, 'episode')}")
    legend = "± = within-run std of the online reward / optimum (oscillation)"
    small = ("n11", "n21", "n41")  # the dissertation's 10, 20 and 40 states
    claims = []
    if all(a in stats and stats[a]["greedy_runs"] is not None for a in small):
        # "up to 40, it learns well and converges to an almost optimal policy" (pp. 44-45):
        # every size up to 40 states, so the worst of them, reaches almost optimal
        # (threshold >= 0.9 of the optimum in CATALOGUE.md)
        evidence = Evidence(
            statistic=(f"smallest over {', '.join(str(size_of(a)) for a in small)} states of the mean over runs of "
                       f"the late greedy reward ({late})"),
            samples=tuple(stats[a]["greedy_runs"] for a in small),
            fn=lambda *sizes: min(g.mean() for g in sizes))
        note = legend
        below = [a for a in small if not stats[a]["converged"]]
        if below:
            note += f"; below {almost():.0%}: " + ", ".join(
                f"{size_of(a)} states ({_pct(stats[a]['share_almost'])} of its late greedy evaluations almost optimal)"
                for a in below)
            if any(stats[a]["late_rv"] < 5 for a in below):
                note += " (late mean #RV " + ", ".join(f"{stats[a]['late_rv']:.1f}" for a in small) + \
                        ": the online RVM loses its RVs; see the notes)"
        claims.append(Claim("C-3.3-small-learn", "sizes <= 40 converge to an almost optimal policy",
                            "; ".join(_fmt(a, stats[a]) for a in small), note=note, evidence=evidence))
    else:
        claims.append(Claim("C-3.3-small-learn", "sizes <= 40 converge to an almost optimal policy",
                            "needs the n11, n21 and n41 arms with greedy evaluations"))
    if "n101" in stats and stats["n101"]["greedy_runs"] is not None:
        s = stats["n101"]
        note = legend
        qr = s.get("q_range")
        if qr and qr["outside"] > 0.5:
            note += (f"; the TD fit diverges: in {qr['outside']:.0%} of the runs the final Q "
                     f"leaves the feasible [0, {qr['bound']:.0f}] (median max abs(Q) {qr['max_abs']:.3g}), not an "
                     "oscillation around a good policy (notes)")
        # "not all states are explored so it oscillates" (p. 45): the 100-state chain does not
        # converge, its late greedy reward stays below almost optimal (threshold < 0.9 in
        # CATALOGUE.md, the level of C-3.3-small-learn); the oscillation itself is shown (±)
        evidence = Evidence(statistic=f"mean over runs of the 101-state chain's late greedy reward ({late})",
                            samples=(s["greedy_runs"],), fn=np.mean)
        claims.append(Claim("C-3.3-large-oscillates", "size 100 does not converge (oscillates) within 500 episodes",
                            _fmt("n101", s), note=note, evidence=evidence))
    else:
        claims.append(Claim("C-3.3-large-oscillates", "size 100 does not converge within 500 episodes",
                            "needs the n101 arm with greedy evaluations"))
    return claims


def rewarded_states(n: int) -> int:
    """How many states of the n-state chain earn a reward (sbrl.envs.chain's R(s, a))."""
    from sbrl.envs.chain import ChainEnv

    env = ChainEnv(n_states=n)
    return sum(env.reward(s, 0) > 0 for s in range(-env.b, env.b + 1))


def _notes(stats, runs):
    import json

    from sbrl.report import counted
    from sbrl.report.notes import hand_written

    from experiments._online import REWARD_RANGE

    claim_rvs = [stats[a]["late_rv"] for a in ARMS if a in stats]
    rv_range = (f"while the late mean #RV of the claim arms lies between {min(claim_rvs):.1f} and "
                f"{max(claim_rvs):.1f}" if claim_rvs else "")
    episodes, steps = runs.param("agent.n_episodes"), runs.param("agent.steps_per_episode")
    claim_gamma = "/".join(sorted({runs.param("fa.gamma", a) for a in ARMS if a in runs.arms})) or "?"
    bounds = runs.param("fa.bounds", default="None")
    if bounds in ("None", "null"):
        scaling = "each chain's own bounds (a width relative to the chain)"
    else:
        (low, *_), (high, *_) = json.loads(bounds)
        scaling = f"the bounds {bounds} (a width fixed in states, as on the {high - low + 1:g}-state chain)"
    arms = sorted(stats, key=size_of)
    sizes = [size_of(a) for a in arms]
    rows = ["## Per arm (last-window statistics, relative to the optimum)", "",
            f"The arms {arms[0]}–{arms[-1]} use γ_k = {claim_gamma} on inputs standardised by {scaling}; "
            "k(neighbour states) is the kernel between neighbouring states under that scaling." if arms else "", "",
            "| arm | states | k(neighbour states) | optimum (reward/step) | greedy (mean, worst run) "
            "| late greedy evaluations almost optimal | online (mean ± within-run std) | #RV |",
            "|---|---|---|---|---|---|---|---|"]
    for arm in arms:
        s = stats[arm]
        g = s["greedy"]
        rows.append(f"| {arm} | {size_of(arm)} | "
                    + ("–" if s.get("k_neighbour") is None else f"{s['k_neighbour']:.3f}")
                    + f" | {s['optimal']:.3f} | "
                    + (f"{g['mean']:.3f}, {g['min_run']:.3f}" if g else "–")
                    + f" | {_pct(s['share_almost'])}"
                    + f" | {s['online']['mean']:.3f} ± {s['online']['within']:.3f} | {s['late_rv']:.1f} |")
    r_low, r_high = REWARD_RANGE
    rows += ["", f"A greedy evaluation is almost optimal at >= {almost():.0%} of the optimum; the share is over the "
             "late evaluations of all runs. A size that fails with a high share oscillates around the optimal policy; "
             "with a low share it is stuck away from it.",
             "", "Under the primary reading the width is fixed in states (the same k(neighbour states) at every size); "
             "under `chain_kernel_relative` one γ_k on inputs standardised by each chain's bounds is one width "
             f"relative to the chain: narrow in states on the short chains (near tabular at {min(sizes, default=0)} "
             "states) and broad on "
             f"the long ones{' (' + rv_range.removeprefix('while ') + ')' if rv_range else ''}.",
             "", "## Final Q against the feasible range", "",
             *q_range_rows({a: stats[a]["q_range"] for a in arms if stats[a].get("q_range")}, str),
             "", f"Rewards are {r_low:g} or {r_high:g}, so every policy's Q lies in [{r_low:g}/(1 − γ), "
             f"{r_high:g}/(1 − γ)]. A final Q far outside it is a "
             "diverged TD fit: the kernel of a long chain is broad in states (k(neighbour states) above), "
             "s and s' have nearly the same features, and fitting y = r + γ Q(s', a') at s exactly (β from the "
             "stored samples, whose refreshed targets the model already fits) takes large weights on nearly "
             "collinear RVs (the last two columns: max kernel value between two RVs of the final model, max weight).",
             "", "## Protocol and choices", "",
             "- Sizes: the env has 2b + 1 states, so the dissertation's "
             + ", ".join(f"{PAPER_SIZE.get(n, '?')}" for n in sizes) + " are run as "
             + ", ".join(f"{n} (b = {(n - 1) // 2})" for n in sizes) + "; the rewarded states, R(s, a) = "
             f"{r_high:g} for |s| < b/10: " + ", ".join(f"{rewarded_states(n)} of {n}" for n in sizes) + ".",
             "- Absorbing ends (the dissertation's equation, the env default): the optimum from a uniform start "
             f"is below {r_high:g} per step, hence the curves relative to the DP optimum over {steps}-step episodes.",
             f"- {episodes} episodes of {steps} steps per run. Each episode starts from a uniform random state (the "
             f"env's start distribution); ε decays per episode from {runs.param('exploration.start')} to "
             f"{runs.param('exploration.end')} over the {runs.param('exploration.steps')} episodes.",
             f"- boRVM l = {runs.param('fa.buffer_size')}, RBF γ_k = {claim_gamma} on (state index, action) "
             f"standardised by {scaling} (sbrl.kernels; pilots in conf/experiment/fig_3_3.yaml).",
             f"- β from the stored samples only (RVs and buffer; `fa.beta_memory={runs.param('fa.beta_memory')}`, "
             "the orvm_rl default): eq. 2.14 on the oRVM's Φ. See below for why not the pooled estimate the "
             "OnlineRVM uses for regression.",
             "- Greedy evaluation: exact (transition table), from every state, every "
             f"{counted(runs.param('agent.eval_every'), 'episode').removeprefix('1 ')}.",
             "", "## Why β comes from the stored samples", "",
             hand_written(PILOT_NOTES, PILOT_NOTES_ABOUT)]
    return "\n".join(rows)


#: what the pilot runs behind ``fa.beta_memory=0`` showed (they are not the runs of a report)
PILOT_NOTES_ABOUT = "the pilot runs of 2026-12-12 behind `fa.beta_memory=0`"
PILOT_NOTES = """\
- For fixed regression targets (fig-3.1) the OnlineRVM pools the residuals of every forgotten
  sample into β. Under Algorithm 1 that estimate collapses: when the agent first reaches the
  goal the TD targets there grow fast (max Q at the goal 1 → 15–18 within an episode), the
  stale residuals of forgotten samples keep β low for the rest of the run (≈ 4000 → 3), and
  with the refreshed RV targets the low-β model prunes its RVs; with no RV left Q ≡ 0 and the
  refreshed targets are 0.
- Pilot, 21 states, seed 0, 100 episodes (ε 1 → 0.01 over the 100; γ_k = 100): pooled β
  (`fa.beta_memory=null`) 0 RVs for most of the run, greedy 0.001–0.05 of 0.896; a 100- or
  1000-sample memory of forgotten residuals, the same; stored samples only: greedy 0.896
  (optimal) at episodes 10–70, then oscillating. Earlier pilots: without the RV-target
  refresh (`agent.refresh_targets=false`) or with a fixed β = 100
  (`fa.fit_beta=false fa.beta_init=100`) the chain also learns.
- The chain's absorbing ends add long zero-reward stretches at one input.
"""
