"""Pole balancing with practice: fRVM-RL vs RVM-RL, neural fitted Q and GPTD (Figure 6.4, section 6.3.2).

The ``frvm`` arm practises on 100 samples of the dynamics (random-action steps from the
env's start distribution, near upright; state-change targets; one RVM per state dimension,
γ_k = 20, at most 100 iterations; :mod:`sbrl.practice`), then runs fRVM-RL on the union of
their RVs (γ_k = 20, c = 0.2; :mod:`sbrl.agents.frvm_rl`). The other arms are fig-4.6's,
every arm for 100 minibatches of 1000 samples. After every minibatch, greedy 1000-step
episodes from fig-4.6's 3 fixed start states give the average reward per step (1.0: the
pole within π/3 of upright throughout). The job and its logged practice diagnostics are
fig-6.3's (:func:`experiments.fig_6_3.run`).

Claims (thresholds in CATALOGUE.md; "the optimum" is C-4.6-rvm-balances's level, 0.9):

- C-6.4-faster: on the mean curves over runs, the first minibatch m from which the next
  :data:`WINDOW` evaluations average at least 0.9 (never within the run: 101); RVM-RL's m −
  fRVM-RL's m, in minibatches (the text: "more than 40").
- C-6.4-baselines-fail: each run's mean reward over minibatches 91–100; NN's and GPTD's
  means over runs both below 0.9 (the smaller margin of the two).
"""

from __future__ import annotations

from experiments.fig_4_6 import near_one, per_run_level
from experiments.fig_6_3 import HISTORY_KEYS, finish, first_reach, minibatch_xlabel, plot_curves
from experiments.fig_6_3 import run  # noqa: F401  (the job: practice + fRVM-RL, or chapter 4's)

CLAIMS = ("C-6.4-faster", "C-6.4-baselines-fail")

#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = ("the 50 paper runs (4 arms × 10 seeds, and fRVM-RL's 10 under practice_from_starts) of "
                    "2026-12-17 at commits 6dd6996 and fc1a3e1")
PAPER_NOTES_COMMITS = ("6dd6996", "fc1a3e1")
PAPER_NOTES = """\
- **Practice gives 68-85 bases, the text 7-20.** The 100 practice samples are one stretch of
  a random-action episode, in which the full-swing pole falls and turns over (in a pilot the
  angle's spread was 1.3 rad); at γ_k = 20 each state dimension's RVM keeps 38-49 RVs, every
  fit at the 100-iteration cap, with noise variances 1e-6 to 1e-4 (deterministic dynamics).
  One step from each of 100 fresh starts instead (`practice_from_starts`) gives 6-12 bases,
  the text's range.
- **fRVM-RL's fixed-basis fitted Q diverges.** Its Bellman targets grow within a few
  minibatches (seed 1: mean target 0.25 at minibatch 1, 28 at 5, past 1/(1 − γ) = 100 at 8) and
  pass the divergence bound in every run (minibatches 4-16), where learning stops; the frozen
  policies average 0.42 over minibatches 91-100. The 5-9 bases of `practice_from_starts` drift
  less (the targets' RMSE passes 100 in 4 of 10 runs, the divergence bound in 1, at minibatch
  38) but do not learn either: 0.41 over minibatches 91-100 (runs 0.36-0.45), the mean curve
  never above 0.44. C-6.4-faster fails under both readings.
- **RVM-RL does not reach the optimum in 100 minibatches either** (0.49 over minibatches
  91-100; fig-4.6's C-4.6-rvm-balances fails the same way), so C-6.4-faster compares two
  curves that never reach 0.9: 0 minibatches saved, fails.
- **The baselines half-fail.** NN averages 0.81 over minibatches 91-100 and balances in 5 of
  10 runs (mean curve up to 0.95 at minibatch 97); GPTD 0.41. C-6.4-baselines-fail is
  inconclusive on 10 runs (~19 per arm would decide it).
"""
WINDOW = 10  # minibatches: a curve has reached the optimum at m when its mean over m .. m + WINDOW − 1 has
END = 10     # minibatches: a run's level within 100 minibatches is its mean over the last END


def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import PaperNotes, Rendered, curves_by_arm

    history = runs.metric_history(["mean_reward"] + HISTORY_KEYS)
    curves = curves_by_arm(history, "mean_reward")
    # the curves above the bases, one column: readable at a page's width
    fig, (ax, ax_rv) = plt.subplots(2, 1, figsize=(9, 7.6), gridspec_kw={"height_ratios": [2, 1]})
    plot_curves(ax, curves)
    ax.axhline(near_one(), color="grey", linestyle=":", linewidth=1)
    ax.set_xlabel(minibatch_xlabel(runs))
    ax.set_ylabel("average reward per step (greedy)")
    ax.set_ylim(-0.02, 1.05)
    ax.set_title(f"fig-6.4: pole balancing with practice ({runs.profile}, {len(runs)} runs): mean with 95% bootstrap "
                 f"band;\ndashed: interquartile mean over runs; dotted: the level read as the optimum", fontsize=10)
    ax.legend(fontsize=8, ncol=2)
    data, notes = finish(fig, ax_rv, runs, history, curves)
    paper_notes = PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS, commits=PAPER_NOTES_COMMITS)
    return Rendered(figure=fig, data=data, claims=claims(curves), notes=notes, paper_notes=paper_notes)


def claims(curves):
    from sbrl.report import Claim, Evidence
    from sbrl.report.verdicts import margins

    level = near_one()
    out = []
    if all(a in curves for a in ("frvm", "rvm")):
        f, r = curves["frvm"][1], curves["rvm"][1]
        n = min(f.shape[1], r.shape[1]) - 1
        window = min(WINDOW, n)

        def reached(c):
            return first_reach(c, level, window, below=False)

        t_f, t_r = reached(f.mean(axis=0)), reached(r.mean(axis=0))
        # "Comparing to the RVM-RL, fRVM-RL can save more than 40 mini-batches that contain more than
        # 40,000 samples" (§6.3.2, p. 94): minibatches between the two mean curves reaching the optimum
        faster = Evidence(
            statistic=f"on the mean curves over runs: the first minibatch from which the next {window} evaluations "
                      f"average at least {level:g} ({n + 1} if never); RVM-RL's − fRVM-RL's, in minibatches",
            samples=(f[:, : n + 1], r[:, : n + 1]),
            fn=lambda fc, rc: float(reached(rc.mean(axis=0)) - reached(fc.mean(axis=0))))
        out.append(Claim(
            "C-6.4-faster", "fRVM-RL reaches the optimum more than 40 minibatches before RVM-RL",
            f"{level:g} reached at minibatch {t_f} by fRVM-RL, {t_r} by RVM-RL ({n + 1}: never within {n})",
            evidence=faster,
            note=f"per run, minibatch reaching {level:g}: fRVM-RL {', '.join(str(reached(c)) for c in f)}; "
                 f"RVM-RL {', '.join(str(reached(c)) for c in r)} ({n + 1}: never)"))
    else:
        out.append(Claim("C-6.4-faster", "fRVM-RL reaches the optimum more than 40 minibatches before RVM-RL",
                         "needs the frvm and rvm arms"))

    if all(a in curves for a in ("nn", "gptd")):
        n = min(curves[a][1].shape[1] for a in ("nn", "gptd")) - 1
        w = min(END, n)
        nn, gptd = per_run_level(curves["nn"][1], n, w), per_run_level(curves["gptd"][1], n, w)
        # "even with the best parameters, we cannot make the two function approximators work in 100
        # minibatches" (§6.3.2, p. 94): both arms' levels at the end of the run below the optimum
        fail = Evidence(
            statistic=f"each run's mean reward over minibatches {n - w + 1}-{n}; the smaller margin of the means over "
                      f"runs, {level:g} − NN's and {level:g} − GPTD's",
            samples=(nn, gptd), fn=lambda a, b: margins((a.mean(), "<", level), (b.mean(), "<", level)))
        out.append(Claim(
            "C-6.4-baselines-fail", "NN and GPTD do not learn within 100 minibatches",
            f"NN {nn.mean():.3f}, GPTD {gptd.mean():.3f} (minibatches {n - w + 1}-{n})", evidence=fail,
            note=f"runs at or above {level:g}: NN {int((nn >= level).sum())}/{len(nn)}, "
                 f"GPTD {int((gptd >= level).sum())}/{len(gptd)}"))
    else:
        out.append(Claim("C-6.4-baselines-fail", "NN and GPTD do not learn within 100 minibatches",
                         "needs the nn and gptd arms"))
    return out
