"""The kernel width γ_k and three practice options on pole balancing (Figure 6.5, section 6.4.1).

For each practice option — (a) random sampling of the state box, (b) dynamic sampling with
next-state targets, (c) dynamic sampling with state-change targets (:mod:`sbrl.practice`;
``conf/arm/fig_6_5/``) — and each γ_k of the sweep (``fa.gamma``, the same width for practice
and for fRVM-RL: "The RBF kernel parameter γ_k is not changed ... to accommodate the achieved
knowledge", §6.3.1), 10 runs of practice + fRVM-RL as fig-6.4's arm. The job is fig-6.3's
(:func:`experiments.fig_6_3.run`); the arm's name carries γ_k (``random_g0.1``), so every
(option, γ_k) is one arm of the report. Per run:

- **bases after practice**: ``practice_n_basis``, the union of the per-dimension RVs;
- **active bases after RL**: ``final_n_active_rv``, the bases whose fRVM-RL weight has
  |w| > 1e-5 at the end ("counting the weights greater than 1.0 × 10⁻⁵ in magnitude");
- **area under the reward curve**: the sum over the minibatches 1..n of the greedy
  evaluation's average reward per step (each in [0, 1], so the area lies in [0, n]; the text's
  "mean of the area under the mean reward curve" is its mean over runs).

Claims (thresholds in CATALOGUE.md), on the means over runs of each (option, γ_k):

- C-6.5-more-rvs: for each option, Spearman's rank correlation between γ_k and the mean
  bases after practice; the smallest of the three.
- C-6.5-fewer-active: for each dynamics option, Spearman's rank correlation between γ_k and
  the mean active bases after RL; the larger (the weaker fall) of the two.
- C-6.5-random-more: two conditions, the smaller margin: at every γ_k random sampling's mean
  basis exceeds both dynamics options' (the smallest difference, in bases); and random
  sampling's active share (mean active / mean basis, over its γ_k values) is at least
  :data:`NEARLY_ALL` ("the active RVs are spread over almost all of the basis").
"""

from __future__ import annotations

from typing import Dict, List, Tuple

import numpy as np

from experiments.fig_6_3 import ACTIVE_TEXT
from experiments.fig_6_3 import run  # noqa: F401  (the job: practice + fRVM-RL)

CLAIMS = ("C-6.5-more-rvs", "C-6.5-fewer-active", "C-6.5-random-more")
OPTIONS = ("random", "dynamics_next", "dynamics_change")
LABELS = {"random": "(a) random sampling", "dynamics_next": "(b) dynamics, next state",
          "dynamics_change": "(c) dynamics, state change"}
NEARLY_ALL = 0.9  # "almost all of the basis": an active share of at least 90%

#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = ("the 250 paper runs (3 options × 5 values of γ_k × 10 seeds, and the dynamics options' 100 under "
                    "practice_from_starts) of 2026-12-17 at commits 633710d and 4901029")
PAPER_NOTES_COMMITS = ("633710d", "4901029")
PAPER_NOTES = """\
- **The bases after practice grow with γ_k, and random sampling keeps the most** (C-6.5-more-rvs
  and C-6.5-random-more hold): from 8-9 (dynamics) and 25 (random) bases at γ_k = 0.01 to 77 and
  100 at γ_k = 20. Random sampling saturates: from γ_k = 5 nearly every one of its 100 samples
  is a basis. The counts are the text's trend, not its level: fig-6.4's γ_k = 20 gives 77 bases
  where the text has 7-20 (fig-6.4's notes).
- **The active bases rise with γ_k instead of falling** (C-6.5-fewer-active fails: ρ = +1 for
  both dynamics options). Part of it is divergence: at γ_k ≥ 5 every run's Bellman targets pass
  the divergence bound (minibatches 4-37) and learning stops with every weight still non-zero
  — a switched-off basis fades by (1 − c) = 0.8 per minibatch and needs about 50 minibatches
  to fall below 1e-5 — and at γ_k = 1, 1, 3 and 10 runs of 10 stop (state change, next state,
  random; minibatches 28-96). But the rise is there in the runs that never stopped too:
  1.4-1.8 active bases of 8-9 at γ_k = 0.01, 26-27 of 30-33 at 0.1.
- **No option and no γ_k learns to balance.** The area under the reward curve stays at 30-41
  of a possible 100 (an average reward of 0.3-0.4 per step, near the untrained agents' 0.33 at
  minibatch 0); the broad kernel γ_k = 0.01 gives the steadiest areas (sd 1.2-1.5, a policy that
  barely changes), the narrow ones the most varied (sd up to 18). The text's areas are not
  given in numbers (their variation, 1.06-6.89, is); its fig-6.4 balances with γ_k = 20.
- **Under `practice_from_starts`** (each dynamics sample one step from a fresh start) the
  dynamics options keep 4-14 bases (at γ_k = 20: 7.6 and 14.3, inside the text's 7-20), still
  growing with γ_k (C-6.5-more-rvs inconclusive, ρ = 1 [0.7, 1]); far fewer runs stop (7-8 of
  10 at γ_k = 5, 1 at 20); the active bases still rise with γ_k (0 at 0.01, where every weight
  fades, to 7-14 at 20: C-6.5-fewer-active fails again); random sampling, unchanged, keeps far
  more (C-6.5-random-more holds). The areas stay at 34-42: no balancing under either reading.
"""


def arm_name(option: str, gamma: float) -> str:
    """The arm of one (practice option, γ_k): ``conf/arm/fig_6_5/<option>.yaml``'s
    ``<option>_g${fa.gamma}`` (γ_k as its float text)."""
    return f"{option}_g{float(gamma)}"


def parse_arm(arm: str) -> Tuple[str, float]:
    option, _, gamma = arm.rpartition("_g")
    return option, float(gamma)


def arm_option(arm: str) -> str:
    """The ``conf/arm/fig_6_5/`` option of an arm (``random_g0.1`` → ``random``): what a
    reading is checked against (a reading of the practice does not depend on γ_k)."""
    return parse_arm(arm)[0]


def sweep_arms(spec: dict, profile: str) -> List[str]:
    """The arms the sweep runs at ``profile``: every option × every γ_k of the scale's grid."""
    arms = [a.strip().rsplit("/", 1)[-1] for a in str(spec["hydra"]["sweeper"]["params"]["arm"]).split(",")]
    gammas = [float(g) for g in str(spec["scales"][profile]["gammas"]).split(",")]
    return [arm_name(a, g) for a in arms for g in gammas]


def per_run(runs, history) -> Dict[Tuple[str, float], Dict[str, np.ndarray]]:
    """(option, γ_k) → per-run arrays: ``basis``, ``active``, ``area`` (runs in seed order)."""
    from sbrl.report import curves_by_arm

    curves = curves_by_arm(history, "mean_reward")
    out = {}
    for arm in runs.arms:
        frame = runs.of_arm(arm).sort_values("seed")
        steps, values = curves[arm]
        out[parse_arm(arm)] = {
            "basis": frame["metrics.practice_n_basis"].to_numpy(float),
            "active": frame["metrics.final_n_active_rv"].to_numpy(float),
            "area": values[:, steps >= 1].sum(axis=1),
        }
    return out


def _spearman(gammas, means) -> float:
    from scipy.stats import spearmanr

    if len(gammas) < 2 or np.ptp(means) == 0:
        return 0.0  # one point, or flat: no trend
    return float(spearmanr(gammas, means).statistic)


def report(runs):
    import matplotlib.pyplot as plt
    import pandas as pd

    from sbrl.report import PaperNotes, Rendered

    history = runs.metric_history(["mean_reward", "diverged"])
    values = per_run(runs, history)
    fig, axes = plt.subplots(1, 3, figsize=(10, 4.2), sharey=False)
    rows = []
    for ax, option in zip(axes, OPTIONS):
        gammas = sorted(g for o, g in values if o == option)
        if not gammas:
            ax.set_title(f"{LABELS[option]}: no runs", fontsize=9)
            continue
        mean = {k: np.array([values[(option, g)][k].mean() for g in gammas]) for k in ("basis", "active", "area")}
        ax.plot(gammas, mean["area"], "o-", color="tab:blue", label="area under the reward curve")
        ax.set_xscale("log")
        ax.set_xlabel(r"kernel parameter $\gamma_k$", fontsize=9)
        ax.set_ylabel("mean area under the reward curve", color="tab:blue", fontsize=8.5)
        ax.tick_params(labelsize=8)
        ax.set_ylim(bottom=0)
        twin = ax.twinx()
        twin.plot(gammas, mean["basis"], "-.", marker="s", color="tab:green", label="bases after practice")
        twin.plot(gammas, mean["active"], "--", marker="^", color="tab:red", label=f"active bases after RL (|w| > {ACTIVE_TEXT})")
        twin.set_ylabel("number of bases", fontsize=8.5)
        twin.tick_params(labelsize=8)
        twin.set_ylim(bottom=0)
        ax.set_title(LABELS[option], fontsize=9)
        lines = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
        for g in gammas:
            v = values[(option, g)]
            rows += [{"option": option, "gamma_k": g, "seed": i, "basis": b, "active": a, "area": s}
                     for i, (b, a, s) in enumerate(zip(v["basis"], v["active"], v["area"]))]
    if rows:
        fig.legend(lines, [h.get_label() for h in lines], fontsize=8, loc="lower center", ncol=3)
    fig.suptitle(f"fig-6.5: " r"$\gamma_k$" f" and the practice options, pole balancing ({runs.profile}, {len(runs)} runs); "
                 f"means over runs", fontsize=10)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    data = pd.DataFrame(rows)
    paper_notes = PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS, commits=PAPER_NOTES_COMMITS)
    return Rendered(figure=fig, data=data, claims=claims(values), notes=notes(runs, history, data),
                    paper_notes=paper_notes)


def notes(runs, history, data) -> str:
    from sbrl.report import curves_by_arm

    lines = ["## These runs", "",
             f"- Practice: {runs.param('agent.practice.n_samples')} samples per run for every option, at most "
             f"{runs.param('agent.practice.max_iter')} RVM iterations; fRVM-RL: "
             f"{runs.param('agent.n_minibatches')} minibatches of {runs.param('agent.samples_per_minibatch')} samples, "
             f"c = {runs.param('agent.blend_c')}, discount {runs.param('agent.discount')}; the area is the sum over the "
             f"minibatches of the greedy average reward per step (at most {runs.param('agent.n_minibatches')}).",
             "", "| option | γ_k | runs | bases after practice | active after RL | area (mean ± sd) | fRVM-RL stopped "
             "(targets diverged) |", "|:--|--:|--:|--:|--:|--:|--:|"]
    stopped = curves_by_arm(history, "diverged")
    order = {o: i for i, o in enumerate(OPTIONS)}
    groups = sorted(data.groupby(["option", "gamma_k"]), key=lambda item: (order[item[0][0]], item[0][1]))
    for (option, g), frame in groups:
        arm = arm_name(option, g)
        n_stop = int((stopped[arm][1] > 0).any(axis=1).sum()) if arm in stopped else 0
        lines.append(f"| {LABELS[option]} | {g:g} | {len(frame)} | {frame.basis.mean():.1f} | {frame.active.mean():.1f} | "
                     f"{frame.area.mean():.2f} ± {frame.area.std(ddof=1) if len(frame) > 1 else 0:.2f} | "
                     f"{n_stop} of {len(frame)} |")
    return "\n".join(lines)


def claims(values) -> list:
    from sbrl.report import Claim, Evidence
    from sbrl.report.verdicts import margins

    def grid(option):
        return sorted(g for o, g in values if o == option)

    out = []
    options = [o for o in OPTIONS if grid(o)]
    # "As γ_k grows, the base width for RBF gets smaller, which results in more of RVs" (§6.4.1, p. 97)
    if options:
        keys = [(o, g) for o in options for g in grid(o)]

        def more(*basis, keys=tuple(keys)):  # (bound now: ``keys`` is reused below)
            means = dict(zip(keys, (b.mean() for b in basis)))
            return min(_spearman(grid(o), [means[(o, g)] for g in grid(o)]) for o in options)

        samples = tuple(values[k]["basis"] for k in keys)
        out.append(Claim(
            "C-6.5-more-rvs", "the number of RVs after practice grows with γ_k",
            "; ".join(f"{LABELS[o]}: " + ", ".join(f"{values[(o, g)]['basis'].mean():.1f}" for g in grid(o))
                      + f" at γ_k {', '.join(f'{g:g}' for g in grid(o))}" for o in options),
            evidence=Evidence(statistic="for each practice option, Spearman's rank correlation between γ_k and the mean "
                                        "bases after practice over runs; the smallest over the options",
                              samples=samples, fn=more)))
    else:
        out.append(Claim("C-6.5-more-rvs", "the number of RVs after practice grows with γ_k", "needs runs"))

    # "However, the number of active RVs decreases because only task-related bases will capture the
    # significant mass" (§6.4.1, p. 97), read for dynamic sampling (random sampling: C-6.5-random-more)
    dyn = [o for o in ("dynamics_next", "dynamics_change") if grid(o)]
    if dyn:
        keys = [(o, g) for o in dyn for g in grid(o)]

        def fewer(*active, keys=tuple(keys)):
            means = dict(zip(keys, (a.mean() for a in active)))
            return max(_spearman(grid(o), [means[(o, g)] for g in grid(o)]) for o in dyn)

        out.append(Claim(
            "C-6.5-fewer-active", "with dynamic sampling the active RVs after RL fall as γ_k grows",
            "; ".join(f"{LABELS[o]}: " + ", ".join(f"{values[(o, g)]['active'].mean():.1f}" for g in grid(o))
                      for o in dyn),
            evidence=Evidence(statistic="for each dynamics option, Spearman's rank correlation between γ_k and the mean "
                                        f"active bases (|w| > {ACTIVE_TEXT}) after RL; the larger over the two",
                              samples=tuple(values[k]["active"] for k in keys), fn=fewer)))
    else:
        out.append(Claim("C-6.5-fewer-active", "with dynamic sampling the active RVs fall as γ_k grows",
                         "needs the dynamics options"))

    # "With random sampling, the practice stage generates a larger number of RV bases while dynamic
    # sampling eliminates unnecessary RVs ... when a large number of RVs are used as a fixed basis, the
    # active RVs are spread over almost all of the basis" (§6.4.1, pp. 97-98)
    shared = [g for g in grid("random") if all(g in grid(o) for o in dyn)] if dyn else []
    if shared:
        keys = [("random", g) for g in shared] + [(o, g) for o in dyn for g in shared]

        def random_more(*strata, keys=tuple(keys)):
            means = {k: s for k, s in zip(keys, strata)}
            gap = min(means[("random", g)][:, 0].mean() - max(means[(o, g)][:, 0].mean() for o in dyn) for g in shared)
            share = (np.mean([means[("random", g)][:, 1].mean() for g in shared])
                     / np.mean([means[("random", g)][:, 0].mean() for g in shared]))
            return margins((gap, ">", 0.0), (share, ">=", NEARLY_ALL))

        strata = tuple(np.column_stack([values[k]["basis"], values[k]["active"]]) for k in keys)
        r_basis = np.mean([values[("random", g)]["basis"].mean() for g in shared])
        r_active = np.mean([values[("random", g)]["active"].mean() for g in shared])
        out.append(Claim(
            "C-6.5-random-more", "random sampling keeps more RVs than dynamic sampling, and nearly all stay active",
            "bases after practice per γ_k (" + ", ".join(f"{g:g}" for g in shared) + "): " + "; ".join(
                f"{LABELS[o]} " + ", ".join(f"{values[(o, g)]['basis'].mean():.1f}" for g in shared)
                for o in ("random", *dyn)) + f"; random sampling's active share {r_active / r_basis:.2f}",
            evidence=Evidence(statistic=f"the smaller margin of two conditions: the smallest over γ_k of random "
                                        f"sampling's mean bases minus the larger dynamics option's (> 0, in bases), "
                                        f"and random sampling's active share, mean active / mean bases over its γ_k "
                                        f"values (>= {NEARLY_ALL:g})",
                              samples=strata, fn=random_more)))
    else:
        out.append(Claim("C-6.5-random-more", "random sampling keeps more RVs than dynamic sampling",
                         "needs random and dynamics runs at the same γ_k"))
    return out
