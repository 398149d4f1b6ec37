"""Mountain car learning curves: RVM-RL vs neural fitted Q vs GPTD (Figure 4.3, section 4.2.1).

Every arm learns for 200 minibatches of 1000 samples; after each, greedy episodes of its
current Q from 10 fixed start states (the same for every arm and run) measure the steps to
the goal (1000 when it never gets there). The curves are the mean over 10 runs with a 95%
bootstrap band. "At the end" and "late phase" mean the last 10 and the last 50 minibatches.
"""

from __future__ import annotations


from experiments._rl import run_minibatch_job

CLAIMS = ("C-4.3-rvm-fewest-steps", "C-4.3-nn-oscillates", "C-4.3-gptd-stable-slower")
LABELS = {"rvm": "RVM-RL", "nn": "NN (fitted Q)", "gptd": "GPTD"}
COLORS = {"rvm": "tab:blue", "nn": "tab:orange", "gptd": "tab:green"}
NOTES = """## What we found

- **RVM-RL oscillates; neural fitted Q does not.** With c = 1 (section 4.2.1) the target FA
  is replaced by every accepted minibatch RVM, so each greedy evaluation follows an RVM fitted
  to one minibatch plus ~20 transferred RVs. Most minibatches give a policy that reaches the
  goal in 70-90 steps from all ten start states, but now and then one (often a minibatch
  dominated by a long unsuccessful stretch, whose Bellman targets vary little and so pass the
  RMSE filter easily) breaks the policy for a start state, which then costs 1000 steps: the
  late-phase std of RVM-RL comes from these single-minibatch collapses. The warm-started
  network changes a little per minibatch and settles near the optimum. This is the opposite
  of the dissertation's description (NN oscillating, RVM-RL stable).
- **GPTD stays slow.** With the published γ_k = 0.01 the kernel is nearly constant over the
  normalised state-action box; the ALD dictionary (ν = 0.1) keeps 3-4 bases, Q is almost
  linear in (s, a), and its greedy policy reaches the goal from some start states only.
- **Sparsity.** RVM-RL keeps about 20 RVs (the dissertation: 11.5 on average, Table 4.1).
"""
END, LATE = 10, 50  # minibatches averaged for "at the end"; window of the late phase

run = run_minibatch_job


def late_statistics(curves, end: int = END, late: int = LATE):
    """Per arm: mean steps over the last ``end`` minibatches (mean over runs) and the late
    variation, the within-run std over the last ``late`` minibatches (mean over runs)."""
    stats = {}
    for arm, (steps, values) in curves.items():
        stats[arm] = {"final": float(values[:, -end:].mean()),
                      "variation": float(values[:, -late:].std(axis=1).mean()),
                      "runs": values.shape[0]}
    return stats


def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import Rendered, curves_by_arm, plot_band

    history = runs.metric_history(["steps", "n_rv"])
    curves = curves_by_arm(history, "steps")
    fig, (ax, ax_rv) = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [2, 1]})
    for arm in ("rvm", "nn", "gptd"):
        if arm in curves:
            plot_band(ax, *curves[arm], label=LABELS[arm], color=COLORS[arm])
    ax.set_xlabel("minibatch (1000 samples each)")
    ax.set_ylabel("steps to reach the goal (greedy)")
    ax.set_title(f"fig-4.3: mountain car ({runs.profile}, {len(runs)} runs; 95% bootstrap band)")
    ax.legend()
    rv_curves = curves_by_arm(history, "n_rv")
    for arm in ("rvm", "gptd"):
        if arm in rv_curves:
            plot_band(ax_rv, *rv_curves[arm], label=LABELS[arm], color=COLORS[arm])
    ax_rv.set_xlabel("minibatch")
    ax_rv.set_ylabel("number of bases (RVs / GPTD dictionary)")
    ax_rv.legend()
    fig.tight_layout()

    stats = late_statistics(curves, end=min(END, _n(curves)), late=min(LATE, _n(curves)))
    data = history.pivot_table(index=["arm", "seed", "step"], columns="key", values="value").reset_index()
    return Rendered(figure=fig, data=data, claims=_claims(stats), notes=NOTES)


def _n(curves):
    return min(values.shape[1] for _, values in curves.values())


def _claims(stats):
    from sbrl.report import Claim

    have = all(a in stats for a in ("rvm", "nn", "gptd"))
    fmt = lambda a: f"{LABELS[a]} {stats[a]['final']:.1f} steps (late std {stats[a]['variation']:.1f})"
    if not have:
        missing = "needs the rvm, nn and gptd arms"
        return [Claim(c, "", missing, None) for c in CLAIMS]
    measured = "; ".join(fmt(a) for a in ("rvm", "nn", "gptd"))
    rvm, nn, gptd = stats["rvm"], stats["nn"], stats["gptd"]
    return [
        Claim("C-4.3-rvm-fewest-steps", "RVM-RL needs the fewest steps at the end", measured,
              bool(rvm["final"] < nn["final"] and rvm["final"] < gptd["final"]),
              note=f"final = mean over the last {END} minibatches and all runs"),
        Claim("C-4.3-nn-oscillates", "NN oscillates near the optimum (largest late variation)", measured,
              bool(nn["variation"] > rvm["variation"] and nn["variation"] > gptd["variation"]),
              note=f"variation = within-run std of the steps over the last {LATE} minibatches, mean over runs"),
        Claim("C-4.3-gptd-stable-slower", "GPTD converges stably, to more steps than RVM-RL", measured,
              bool(gptd["final"] > rvm["final"] and gptd["variation"] < nn["variation"]),
              note="stable = late variation below NN's; slower = more final steps than RVM-RL"),
    ]
