"""moRVM-RL vs online GPTD on the continuous marble problem (Figure 3.4, section 3.3).

s = (x, v), a ∈ {−1, 0, 1}, Δt = 0.1, friction 0.2, reward 1 while −1 < x < 1; the walls at
x = ±5 are absorbing (the dissertation's equations). 500 episodes of 500 steps, discount
0.99, 10 runs per arm: moRVM-RL (l = 10, one boRVM per action on the state, eq. 3.1) with
ε-greedy 1 → 0.1 and with softmax τ 3 → 0.005, and online GPTD (GPSARSA, ν = 0.01) on
state-action inputs. Panels (a)–(c) are the dissertation's: the learning episodes' mean
reward per step, mean of the runs with a ±1 std band.

"Good policy" has no number in the text. Ours: the greedy policy (evaluated every 10
episodes from 10 fixed start states) earns at least 80% of the reward per step of a
near-optimal reference, the best switching-line controller a = −sign(x + c v) over a grid of
c, on the same start states (each run logs it as ``reference_reward``). The 80% is the
threshold of C-3.4-morvm-learns in CATALOGUE.md (:func:`good`).
"""

from __future__ import annotations

import numpy as np

from sbrl.envs.marble import DT, X_MAX
from sbrl.report.notes import hand_written
from sbrl.report.verdicts import margins

from experiments._online import (
    REWARD_RANGE,
    SWITCH_GAINS,
    final_q_range,
    late_stats,
    late_window,
    logged_constant,
    plot_mean_std,
    q_range_rows,
    run_online_job,
    tidy_data,
)

CLAIMS = ("C-3.4-morvm-learns", "C-3.4-sparse", "C-3.4-gptd-fails")
ARMS = ("morvm_egreedy", "morvm_softmax", "gptd")
LABELS = {"morvm_egreedy": "moRVM-RL, ε-greedy", "morvm_softmax": "moRVM-RL, softmax", "gptd": "online GPTD"}
PAPER_RVS = {"morvm_egreedy": (19.6, 14, 25), "morvm_softmax": (17.5, 8, 28)}  # mean, min, max
#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = ("the 80 paper runs of 2026-12-22 (commit d08cb2c): 30 of the primary reading, 30 of "
                    "walls_clipped, 20 of guard_loose")
PAPER_NOTES_COMMITS = ("d08cb2c",)
PAPER_NOTES = """\
- **moRVM-RL learns part of the task and then diverges** (primary reading: absorbing walls,
  the reference implementation's guard): by episode 200 its greedy policy earns 72%
  (ε-greedy) and 54% (softmax) of the reference controller's reward, and less at the end
  (35%, 42%). Its final Q leaves the feasible [0, 100] in 9 runs of 10 with either selection
  (median max |Q| 1.9e3 and 311), with RV pairs at kernel values up to 0.98 and weights up
  to 2.4e4: the TD fit of near-collinear RVs diverges, as on the chain.
- **Its RV counts match the dissertation's**: 17.7 (ε-greedy) and 17.9 (softmax) during
  training against 19.6 and 17.5, inside the published ranges.
- **Online GPTD learns** (99% of the reference at the end) with 60 bases, against the
  text's "unsuccessful learning" with 41-45: C-3.4-gptd-fails fails under the primary
  reading. GPTD's kernel width is ours (γ_k = 1, as the moRVM arms); the text gives none.
- **Walls the marble can leave** (`walls_clipped`, 30 runs) help ε-greedy (78% of the
  reference by episode 200, 61% at the end; final Q outside the feasible range in 6 of 10
  runs) and not softmax (39% by episode 200 and at the end, outside the range in 10 of 10,
  median max |Q| 1.7e3): C-3.4-morvm-learns still fails (0.39 [0.22, 0.57] for the worse
  selection). RV counts stay inside the published ranges (18.6, 19.1) and GPTD still learns
  (100%, 65 bases).
- **The stricter near-duplicate guard** (`guard_loose`, cosine 0.99) is the reading that
  matters most: by episode 200 ε-greedy earns 83% and softmax 81% of the reference, the
  largest kernel value between two RVs falls to 0.92-0.96 and fewer runs end outside the
  feasible range (2 and 6 of 10). C-3.4-morvm-learns becomes inconclusive, 0.81 [0.68, 0.87]
  against 0.8; the RV counts (16.1, 16.0) stay inside the published ranges.
- **Another machine, other trajectories, the same verdicts.** The runs of 2026-12-15
  (commit 3123879, an earlier machine and install of this project) gave these nine rows the
  same verdicts with other moRVM-RL numbers (primary: 46% and 64% by episode 200;
  guard_loose: 0.77 [0.66, 0.85]). That commit re-run here gives this machine's run (seed 0,
  ε-greedy: every logged metric but the timings equal, episode by episode, to the run
  rendered above; the 2026-12-15 run differs from episode 1 on), so the difference is the
  environment's arithmetic (BLAS kernels picked for the CPU, or the library builds
  installed then), not the code; GPTD's runs are the same in both.
"""
PAPER_GPTD_BASES = (41, 45)
# "keeps 41-45 bases" (pp. 47-48) is read as a final dictionary within ±25% of that range
BASES_SLACK = 0.25
BY_EPISODE = 200    # "within 200 episodes"

run = run_online_job


def good() -> float:
    """ "Good policy": the share of the reference controller's reward per step a greedy policy
    must earn, the threshold of C-3.4-morvm-learns in CATALOGUE.md (>= 0.8)."""
    from sbrl.report.verdicts import threshold_value

    return threshold_value("C-3.4-morvm-learns")


def _window_mean(steps, values, lo, hi):
    """Per-run mean of the values logged at episodes in (lo, hi]; None if none are."""
    sel = (steps > lo) & (steps <= hi)
    return values[:, sel].mean(axis=1) if sel.any() else None


def arm_stats(history, arms):
    from sbrl.report import curves_by_arm

    learning = history[history.step > 0]
    online, greedy, bases = (curves_by_arm(learning, k) for k in ("reward", "greedy_reward", "n_rv"))
    stats = {}
    for arm in arms:
        ref = logged_constant(history[history.arm == arm], "reference_reward") or 1.0
        steps, values = online[arm]
        n = int(steps[-1])
        w = late_window(n)
        by = min(BY_EPISODE, n)
        s = {"reference": ref, "window": w, "n_episodes": n, "by": by}
        g_steps, g_values = greedy.get(arm, (np.zeros(0), np.zeros((values.shape[0], 0))))
        early = _window_mean(g_steps, g_values, by - w, by)
        late = _window_mean(g_steps, g_values, n - w, n)
        # per run, the greedy reward / reference over the evaluations by episode ``by`` and at the end
        s["greedy_by_runs"] = None if early is None else early / ref
        s["greedy_late_runs"] = None if late is None else late / ref
        s["greedy_by"] = None if early is None else float(early.mean() / ref)
        s["greedy_late"] = None if late is None else float(late.mean() / ref)
        s["online_by"] = float(_window_mean(steps, values, by - w, by).mean() / ref)
        s["online_late"] = late_stats(values / ref, w)
        b_steps, b_values = bases[arm]
        per_run = b_values.mean(axis=1)  # bases used during training, per run
        s["bases_runs"], s["bases_final_runs"] = per_run, b_values[:, -1]
        s["bases_mean"], s["bases_min"], s["bases_max"] = float(per_run.mean()), float(per_run.min()), float(per_run.max())
        s["bases_final"] = float(b_values[:, -1].mean())
        stats[arm] = s
    return stats, online, greedy, bases


def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import PaperNotes, Rendered, plot_band

    history = runs.metric_history(["reward", "greedy_reward", "n_rv", "reference_reward"])
    arms = [a for a in ARMS if a in runs.arms]
    stats, online, greedy, bases = arm_stats(history, arms)

    # a 2 x 3 grid, readable at a page's width: each arm's learning episodes on top, the greedy
    # policies and the bases of all arms below
    fig, grid = plt.subplots(2, 3, figsize=(10.5, 6.6))
    for ax, arm, letter in zip(grid[0], ARMS, "abc"):
        ax.set_title(f"({letter}) {LABELS[arm]}: learning episodes", fontsize=9)
        if arm not in arms:
            ax.text(0.5, 0.5, "no runs", ha="center", transform=ax.transAxes)
            continue
        plot_mean_std(ax, *online[arm], label="mean ± std of runs", color="tab:blue")
        ax.axhline(stats[arm]["reference"], color="k", linestyle=":", linewidth=0.8, label="reference controller")
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel("mean reward per step", fontsize=8.5)
        ax.legend(fontsize=7, loc="lower right")
    ax = grid[1, 0]
    for arm in arms:
        if arm in greedy:
            plot_band(ax, *greedy[arm], label=LABELS[arm])
    if arms:
        ax.axhline(good() * stats[arms[0]]["reference"], color="k", linestyle=":", linewidth=0.8,
                   label=f"{good():.0%} of reference")
    ax.set_title("(d) greedy policy (mean, 95% band)", fontsize=9)
    ax.set_ylabel("reward per step", fontsize=8.5)
    ax.set_ylim(-0.05, 1.05)
    ax.legend(fontsize=7)
    ax = grid[1, 1]
    for arm in arms:
        plot_mean_std(ax, *bases[arm], label=LABELS[arm])
    ax.set_title("(e) bases (mean ± std)", fontsize=9)
    ax.set_ylabel("RVs of all outputs / GPTD dictionary", fontsize=8.5)
    ax.legend(fontsize=7)
    grid[1, 2].axis("off")
    for ax in grid.flat[:5]:
        ax.set_xlabel("episode", fontsize=8.5)
        ax.tick_params(labelsize=8)
    fig.suptitle(f"fig-3.4: marble ({runs.profile}, {len(runs)} runs)", fontsize=10)
    fig.tight_layout()
    q_range = final_q_range(runs, "q_starts")
    for arm in stats:
        stats[arm]["q_range"] = q_range.get(arm)
    return Rendered(figure=fig, data=tidy_data(history), claims=_claims(stats), notes=_notes(stats, runs),
                    paper_notes=PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS, commits=PAPER_NOTES_COMMITS))


def _pct(x):
    return "–" if x is None else f"{x:.0%}"


MORVM = ("morvm_egreedy", "morvm_softmax")


def _arm_param(runs, key, arms) -> str:
    """A config value of the given arms' runs as text ('?' if none logged it)."""
    values = sorted({v for a in arms if a in runs.arms for v in runs.param_values(key, a)})
    return "/".join(values) or "?"


def _gptd_range(stats) -> str:
    """Whether GPTD's final Q stays in the feasible range in these runs."""
    qr = stats.get("gptd", {}).get("q_range")
    if not qr:
        return ""
    if qr["outside"] == 0:
        return " GPTD, with its fixed noise σ₀, stays in range in every run."
    return f" GPTD's final Q leaves it in {qr['outside']:.0%} of the runs."


def _episodes(first: int, last: int) -> str:
    """``episodes 151-200`` (``episode 3`` for one)."""
    return f"episode {last}" if first >= last else f"episodes {first}-{last}"


def _claims(stats):
    from sbrl.report import Claim, Evidence, counted

    claims = []
    level = good()
    if all(a in stats for a in MORVM) and all(stats[a]["greedy_by_runs"] is not None for a in MORVM):
        by, w = stats[MORVM[0]]["by"], stats[MORVM[0]]["window"]
        measured = "; ".join(f"{LABELS[a]}: greedy {_pct(stats[a]['greedy_by'])}, online {_pct(stats[a]['online_by'])} "
                             f"of the reference" for a in MORVM)
        # "learns good policies within 200 episodes" (p. 46), with both selections: the worse
        # of the two reaches a good policy, >= 80% of the reference (threshold in CATALOGUE.md)
        evidence = Evidence(
            statistic=(f"smaller over ε-greedy and softmax of the mean over runs of the greedy reward per step / "
                       f"the reference's ({stats[MORVM[0]]['reference']:.3f}), per run the mean over the "
                       f"evaluations of {_episodes(by - w + 1, by)}"),
            samples=tuple(stats[a]["greedy_by_runs"] for a in MORVM),
            fn=lambda e, s: min(e.mean(), s.mean()))
        note = "reference = the best switching-line controller a = −sign(x + c v) on the same start states"
        below = [a for a in MORVM if stats[a]["greedy_by"] < level]
        diverged = [a for a in below if stats[a].get("q_range") and stats[a]["q_range"]["outside"] > 0.5]
        if diverged:
            note += f"; below {level:.0%}, the TD fit diverges (" + "; ".join(
                f"{LABELS[a]}: final Q outside the feasible [0, {stats[a]['q_range']['bound']:.0f}] in "
                f"{stats[a]['q_range']['outside']:.0%} of runs, median max abs(Q) {stats[a]['q_range']['max_abs']:.3g}"
                for a in diverged) + "; notes)"
        elif below:
            note += f"; below {level:.0%}: see the per-arm table and the pilots in the notes"
        claims.append(Claim("C-3.4-morvm-learns", "moRVM-RL reaches a good policy within 200 episodes (both selections)",
                            measured, note=note, evidence=evidence))
    else:
        claims.append(Claim("C-3.4-morvm-learns", "moRVM-RL reaches a good policy within 200 episodes (both selections)",
                            "needs both moRVM arms with greedy evaluations by episode 200"))
    sparse = "moRVM uses about 20 RVs (ε-greedy 19.6, 14–25; softmax 17.5, 8–28)"
    if all(a in stats for a in MORVM):
        measured = "; ".join(f"{LABELS[a]}: mean {stats[a]['bases_mean']:.1f} (per-run means {stats[a]['bases_min']:.0f}–"
                             f"{stats[a]['bases_max']:.0f}; final {stats[a]['bases_final']:.1f})" for a in MORVM)
        (e_lo, e_hi), (s_lo, s_hi) = (PAPER_RVS[a][1:] for a in MORVM)
        # "19.6 (14-25)" and "17.5 (8-28)" RVs (fig. 3.4, p. 48): each selection's mean count
        # lies inside the dissertation's min-max range for it, every margin >= 0 (threshold)
        evidence = Evidence(
            statistic=(f"smallest margin, in RVs, of the mean over runs of the RVs during training (per run the mean "
                       f"over episodes, all outputs) inside the dissertation's range: ε-greedy [{e_lo}, {e_hi}], "
                       f"softmax [{s_lo}, {s_hi}]"),
            samples=(stats["morvm_egreedy"]["bases_runs"], stats["morvm_softmax"]["bases_runs"]),
            fn=lambda e, s: margins((e.mean(), ">=", e_lo), (e.mean(), "<=", e_hi),
                                    (s.mean(), ">=", s_lo), (s.mean(), "<=", s_hi)))
        claims.append(Claim("C-3.4-sparse", sparse, measured, evidence=evidence))
    else:
        claims.append(Claim("C-3.4-sparse", sparse, "needs both moRVM arms"))
    if "gptd" in stats and stats["gptd"]["greedy_late_runs"] is not None:
        s = stats["gptd"]
        lo, hi = PAPER_GPTD_BASES
        measured = (f"greedy {_pct(s['greedy_late'])} of the reference over the last {counted(s['window'], 'episode')}; "
                    f"{s['bases_final']:.1f} bases at the end (training mean per run {s['bases_min']:.0f}–{s['bases_max']:.0f})")
        # "unsuccessful learning" and "41-45 bases" (pp. 47-48): the greedy reward at the end stays
        # below a good policy's and the final dictionary within ±25% of 41-45; the margins are
        # made unitless (a share of the reference; a ratio to 41 or 45), all > 0 (threshold).
        # A run's greedy reward and its dictionary size are one row of GPTD's stratum.
        evidence = Evidence(
            statistic=(f"smallest margin of: {level:.0%} − mean over runs of the greedy reward / reference over the last "
                       f"{counted(s['window'], 'episode')}; mean final dictionary size / {lo} − {1 - BASES_SLACK:g}; "
                       f"{1 + BASES_SLACK:g} − mean final dictionary size / {hi}"),
            samples=(np.column_stack([s["greedy_late_runs"], s["bases_final_runs"]]),),
            fn=lambda r: margins((r[:, 0].mean(), "<", level), (r[:, 1].mean() / lo, ">=", 1 - BASES_SLACK),
                                 (r[:, 1].mean() / hi, "<=", 1 + BASES_SLACK)))
        claims.append(Claim("C-3.4-gptd-fails", "online GPTD does not learn in 500 episodes, keeps 41–45 bases",
                            measured, evidence=evidence,
                            note=f"bases within ±{BASES_SLACK:.0%} of 41–45: "
                                 f"{(1 - BASES_SLACK) * lo:.0f}–{(1 + BASES_SLACK) * hi:.0f}"))
    else:
        claims.append(Claim("C-3.4-gptd-fails", "online GPTD does not learn", "needs the gptd arm"))
    return claims


def _notes(stats, runs):
    from sbrl.report import counted

    r_low, r_high = REWARD_RANGE

    by = next(iter(stats.values()))["by"] if stats else BY_EPISODE
    rows = ["## Per arm", "", f"| arm | greedy by ep. {by} | greedy at the end | online at the end (± within-run std) "
            "| bases during training (mean, runs min–max) | final bases |", "|---|---|---|---|---|---|"]
    for arm in ARMS:
        if arm not in stats:
            continue
        s = stats[arm]
        rows.append(f"| {LABELS[arm]} | {_pct(s['greedy_by'])} | {_pct(s['greedy_late'])} | "
                    f"{s['online_late']['mean']:.0%} ± {s['online_late']['within']:.0%} | "
                    f"{s['bases_mean']:.1f} ({s['bases_min']:.0f}–{s['bases_max']:.0f}) | {s['bases_final']:.1f} |")
    rows += ["", "Percentages are relative to the reference controller's reward per step.", "",
             "## Final Q at the start states against the feasible range", "",
             *q_range_rows({a: stats[a]["q_range"] for a in ARMS if a in stats and stats[a].get("q_range")},
                           lambda a: LABELS[a]),
             "", f"Rewards are {r_low:g} or {r_high:g}, so every policy's Q lies in [{r_low:g}/(1 − γ), "
             f"{r_high:g}/(1 − γ)]. A final Q far outside it is a "
             f"diverged TD fit. With Δt = {DT:g}, s' is a small step from s; under the broad kernel their features are "
             "nearly equal, and fitting y = r + γ Q(s', a') at s exactly (β from the stored samples, whose "
             "refreshed targets the model already fits) takes large weights on nearly collinear RVs "
             "(the last two columns), which grow without bound as the targets feed back." + _gptd_range(stats),
             "",
             "## Protocol and choices", "",
             "- Absorbing walls (the dissertation's equations, the env default): a marble that reaches "
             f"x = ±{X_MAX:g} stays there with v = 0 and earns {r_low:g} for the rest of the episode.",
             f"- Start: x ~ U(−{X_MAX:g}, {X_MAX:g}), v = 0 at every episode (the env's distribution); exploration "
             "decays once per episode.",
             f"- {runs.param('agent.n_episodes')} episodes of {runs.param('agent.steps_per_episode')} steps per run.",
             f"- moRVM-RL: one boRVM (l = {_arm_param(runs, 'fa.buffer_size', MORVM)}) per action on (x, v) "
             "standardised by the env's bounds (sbrl.kernels), "
             f"RBF γ_k = {_arm_param(runs, 'fa.gamma', MORVM)}; only the output of the action taken learns from a "
             "sample, re-estimating its own β from "
             f"its stored samples (`fa.beta_memory={_arm_param(runs, 'fa.beta_memory', MORVM)}`, the morvm_rl "
             "default; why: the fig-3.3 notes).",
             f"- GPTD: GPSARSA on (x, v, a) standardised by the bounds, ν = {_arm_param(runs, 'fa.nu', ('gptd',))}, "
             f"σ₀ = {_arm_param(runs, 'fa.sigma0', ('gptd',))}, γ_k = {_arm_param(runs, 'fa.gamma', ('gptd',))} "
             "(pilot in conf/arm/fig_3_4/morvm_egreedy.yaml), ε-greedy "
             f"{_arm_param(runs, 'exploration.start', ('gptd',))} → {_arm_param(runs, 'exploration.end', ('gptd',))}.",
             f"- Greedy evaluation every {counted(runs.param('agent.eval_every'), 'episode').removeprefix('1 ')} "
             f"from {counted(runs.param('evaluation.n_start_states'), 'fixed start state')}; reference = the best "
             "switching-line "
             f"controller a = −sign(x + c v), c ∈ [{SWITCH_GAINS[0]:g}, {SWITCH_GAINS[-1]:g}], on the same states.",
             "", "## Pilots", "", hand_written(PILOT_NOTES, PILOT_NOTES_ABOUT)]
    return "\n".join(rows)


#: what the single-seed pilots behind the configs showed (they are not the runs of a report)
PILOT_NOTES_ABOUT = "the single-seed pilot runs of 2026-12-12 to 2026-12-15, on a 500-episode exploration schedule"
PILOT_NOTES = """\
- ε-greedy, seed 0: greedy 0.88 of the reference at episode 180. Seed 1: 0.95 at episode 300,
  then every output's β falls below 0.01 and the greedy reward to 0.01 by episode 400.
  Softmax, seed 0: 0.76 at episode 200; seed 1: at most 0.02 except 0.68 at episode 450.
- With β pooled over every forgotten residual (`fa.beta_memory=null`) the ε-greedy outputs
  lose all their RVs (seed 0, 200 episodes); an earlier 40-episode pilot with it found no
  width (γ_k = 1, 3, 10, 30) that kept its RVs. Without the RV-target refresh or with a fixed
  β = 100 the outputs kept 60–230 RVs but did not learn in 40 episodes; with the fixed β = 100
  the stored targets reached 1e20 within three episodes.
- Narrower kernels (γ_k = 3, 10; seeds 0, 1, 250 episodes) and refreshing only the RVs'
  targets (Algorithm 1's literal t_RV, buffer targets kept; seeds 0, 1, both selections) did
  not learn either: the greedy reward passed 0.8 only in single evaluations (at most 0.88) and
  was mostly below 0.3.
- Online GPTD learns at every width tried (γ_k = 1, 3, 10: greedy 95–98% of the reference
  after 40 episodes) with 54, 105 and 224 bases.
"""
