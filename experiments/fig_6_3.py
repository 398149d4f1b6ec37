"""Mountain car with practice: fRVM-RL vs RVM-RL, neural fitted Q and GPTD (Figure 6.3, section 6.3.1).

The ``frvm`` arm runs Algorithm 3: practice (:mod:`sbrl.practice`: 1000 random states in the
text's box, one RVM per state dimension on the state changes, the union of their RVs the
fixed basis), then fRVM-RL (:mod:`sbrl.agents.frvm_rl`: chapter 4's fitted-Q loop with a
fixed-basis RVM on that basis, w ← (1 − c) w_t + c w_{t+1}). The other arms are fig-4.3's,
with this section's discount 0.9. After every minibatch, greedy episodes from fig-4.3's 10
fixed start states measure the steps to the goal (1000 when never reached).

Each frvm run logs its practice at step 0 (``practice_*``: per state dimension d the
training RMSE, target variance, noise variance 1/β, mean predictive variance, log evidence
and RV count; the basis size after de-duplication; the shares of practice states and of
bases inside the env's state bounds), the active bases |w| > 1e-5 per minibatch
(``n_active_rv``) and at the end (``final_n_active_rv``).

Claims (thresholds in CATALOGUE.md):

- C-6.3-practice-rvs: the mean practised basis size over runs inside the text's 12–18.
- C-6.3-faster: on the mean curves over runs, the first minibatch m from which the next
  :data:`WINDOW` evaluations average at most (1 + :data:`TOL`) × the worse of the two arms'
  final levels (mean of the last :data:`END` minibatches); RVM-RL's m − fRVM-RL's m, in
  minibatches ("100 fewer mini-batches", read as at least 50).
- C-6.3-no-jumpstart: each run's mean steps over minibatches 1–:data:`START`; the spread of
  the four arms' means over runs, (max − min) / max.
"""

from __future__ import annotations

import logging
import inspect
import warnings
from typing import Optional

import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig
from tqdm import tqdm

from experiments._rl import build_fa, build_heuristics, run_minibatch_job
from experiments.fig_4_3 import COLORS as COLORS_4, FIT_KEYS, LABELS as LABELS_4, minibatch_xlabel, plot_iqm
from sbrl.fa.target import KernelExpansion

log = logging.getLogger(__name__)

CLAIMS = ("C-6.3-practice-rvs", "C-6.3-faster", "C-6.3-no-jumpstart")
ARMS = ("frvm", "rvm", "nn", "gptd")
LABELS = {"frvm": "fRVM-RL (practice)", **LABELS_4}
COLORS = {"frvm": "tab:red", **COLORS_4}
END = 10     # minibatches: a curve's final level is its mean over the last END
WINDOW = 10  # minibatches: a curve has reached a level at m when its mean over m .. m + WINDOW − 1 has
TOL = 0.1    # "converges to good performance": within 10% of the worse arm's final level
START = 5    # minibatches: "the starting points of the curves" are minibatches 1 .. START
MAX_LISTED_DIMS = 8  # practice_summary lists each state dimension's diagnostics up to this many
RV_RANGE = (12, 18)  # "10 repetitions ... different numbers of RVs, ranging from 12 to 18"
#: the rewards of chapter 6's tasks lie in this range (mountain car −1 per step, pole balancing 0 or 1):
#: no Q can exceed max |r| / (1 − γ)
REWARD_RANGE = (-1.0, 1.0)
#: the weight magnitude above which a basis counts as active (section 6.4's "weights greater than
#: 1.0 × 10⁻⁵ in magnitude"): the default of the target FA's n_active, which the job logs
ACTIVE = inspect.signature(KernelExpansion.n_active).parameters["threshold"].default
ACTIVE_TEXT = np.format_float_scientific(ACTIVE, trim="-", exp_digits=1)  # "1e-5"

#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = ("the 50 paper runs (4 arms × 10 seeds, and fRVM-RL's 10 under practice_velocity_env) of "
                    "2026-12-17 at commit 6dd6996")
PAPER_NOTES_COMMITS = ("6dd6996",)
PAPER_NOTES = """\
- **Practice does not give a small basis.** Every practice RVM stops at the text's
  100-iteration cap with 100 RVs (one basis added per iteration), so the basis is the union of
  two 100-RV sets, 146-160 bases (98-117 under `practice_velocity_env`); the text has 12-18.
  The cap, not the data, sets the count: run to convergence on one of these practice sets (1000
  random states, γ_k = 1), the two RVMs keep 588 and 703 RVs of 1000, with noise variances
  5e-7 and 2e-4 against target variances 0.005 and 1.2 — the state changes of deterministic
  dynamics have no noise for the RVM to explain away, so every basis adds evidence. The text's
  12-18 needs an RVM that stops much earlier or models much more noise than its stated
  settings do here.
- **The stated practice box lies mostly outside the task.** With ẋ ∈ [−2, 2] (the primary
  reading) 3.5% of the practice states, and 0.2% of the practised bases, are inside the env's
  velocity bounds ±0.07: the bases are features of states the agent never visits, and only
  8-15 of them keep a weight after RL. The env's own bounds (`practice_velocity_env`) put the
  bases where the car goes.
- **fRVM-RL learns less than RVM-RL, not faster.** Primary: fRVM-RL's last 10 minibatches
  average 887 steps (most evaluations time out at 1000) against RVM-RL's 377;
  under `practice_velocity_env` 591. Its fixed-basis fitted Q also drifts: the Bellman
  targets' RMSE passes 1/(1 − γ) = 10 in 8 of 10 runs, and 5 runs pass the divergence bound and
  stop learning (minibatches 92-172). C-6.3-faster fails under both readings (the primary's
  statistic is degenerate: the worse arm's final level, 887 steps, is reached at once).
- **A jump start after all.** Before any minibatch the practised Q already reaches the goal
  from some start states (step 0: 814 steps, 390 under `practice_velocity_env`, against 1000
  for every other arm: w_practice predicts the state change, and greedy actions on it happen to
  push the car), and GPTD's first minibatches are far better than the others'; the arms'
  starting points differ by 44% (C-6.3-no-jumpstart fails).
"""


# --------------------------------------------------------------------------------------
# The job
# --------------------------------------------------------------------------------------
def build_frvm_rl(cfg: DictConfig, practised):
    """The fRVM-RL agent of an arm with ``agent.kind: frvm_rl`` on a practised basis
    (:class:`sbrl.practice.PractisedBasis`): :class:`sbrl.agents.fitted_q.FittedQAgent` with
    the arm's FixedBasisRVM on the basis and the arm's heuristics (accept_all, the union
    blend with c, no transfer) composed into :class:`sbrl.agents.frvm_rl.FixedBasisBlend`."""
    from sbrl.agents.fitted_q import FittedQAgent
    from sbrl.agents.frvm_rl import FixedBasisBlend
    from sbrl.seeding import child_seed, rng

    a = cfg.agent
    fa = build_fa(cfg).set_params(basis=practised.basis)
    filter_, union, transfer = build_heuristics(a)
    blend = FixedBasisBlend(union, practised.basis, practised.weights, practised.intercept)
    return FittedQAgent(
        env_cfg=cfg.env, fa=fa, filter=filter_, blend=blend, transfer=transfer,
        exploration=instantiate(cfg.exploration), rng=rng(cfg.seed, "exploration"),
        env_seed=child_seed(cfg.seed, "env"), gamma=a.discount, samples_per_minibatch=a.samples_per_minibatch,
        warm_start=a.warm_start, kernel_gamma=cfg.fa.gamma, bellman_target=a.bellman_target,
    )


def practise_for(cfg: DictConfig):
    """Run the practice stage of an fRVM-RL arm (``agent.practice``) on the arm's env, with
    the kernel of its fRVM (the env's state-action bounds); the draws come from the run's
    ``practice`` stream. Returns (:class:`sbrl.practice.PractisedBasis`, extra metrics:
    the shares of practice states and of basis states inside the env's state bounds)."""
    from sbrl.agents.common import StateActionInputs, make_env
    from sbrl.practice import practise
    from sbrl.seeding import child_seed, rng

    p = cfg.agent.practice
    env = make_env(cfg.env)
    try:
        inputs = StateActionInputs(env)
        box = None if p.state_low is None else (list(p.state_low), list(p.state_high))
        practised = practise(env, inputs, str(p.mode), str(p.target), int(p.n_samples), float(p.gamma),
                             rng(cfg.seed, "practice"), child_seed(cfg.seed, "practice_env"), box=box,
                             episode_steps=p.episode_steps, max_iter=int(p.max_iter), tol=float(p.tol),
                             initial_weights=str(p.initial_weights))
        low, high = (np.asarray(b, dtype=float) for b in env.unwrapped.state_bounds)
    finally:
        env.close()
    ds = len(low)

    def inside(states):
        states = np.asarray(states, dtype=float).reshape(-1, ds)
        return float(np.mean(np.all((states >= low) & (states <= high), axis=1))) if len(states) else 0.0

    extra = {"practice_states_in_env_bounds": inside(practised.samples.states),
             "practice_basis_in_env_bounds": inside(practised.basis[:, :ds])}
    return practised, extra


def log_practice_npz(run, practised) -> None:
    """The practised basis, its initial weights and the practice samples and targets, as the
    run's ``practice.npz``."""
    run.log_npz("practice", basis=practised.basis, weights=practised.weights, intercept=np.array(practised.intercept),
                states=practised.samples.states, actions=practised.samples.actions,
                next_states=practised.samples.next_states, targets=practised.targets)


def run_frvm_rl_job(cfg: DictConfig, run, practice_metrics=None, observe=None) -> None:
    """Practice, then fRVM-RL for ``agent.n_minibatches`` with greedy evaluation after each
    (:func:`sbrl.agents.fitted_q.run_fitted_q`); logs the practice diagnostics (step 0), the
    learning curve, the final active bases, the practised basis and the final target FA.

    Two hooks let an experiment add its own evidence (box2d-practice): ``practice_metrics(cfg,
    practised)`` returns more step-0 metrics; ``observe(agent, practised, log_metrics, n)``
    may wrap the agent (e.g. keep its evaluations' trajectories) and returns the function
    that logs each minibatch's metrics."""
    from sbrl.agents.common import fixed_start_states
    from sbrl.agents.fitted_q import run_fitted_q

    practised, extra = practise_for(cfg)
    metrics = {**practised.metrics(), **extra, **(practice_metrics(cfg, practised) if practice_metrics else {})}
    run.log_metrics(0, metrics)
    log.info("practice: %d samples, %d bases (RVs per dimension %s)", len(practised.samples),
             len(practised.basis), [int(o["n_rv"]) for o in practised.outputs])
    log_practice_npz(run, practised)
    agent = build_frvm_rl(cfg, practised)
    ev = cfg.evaluation
    starts = fixed_start_states(cfg.env, ev.n_start_states, seed=ev.start_seed)
    n = int(cfg.agent.n_minibatches)
    log_metrics = observe(agent, practised, run.log_metrics, n) if observe else run.log_metrics
    with tqdm(total=n, desc=f"{cfg.figure} {cfg.arm} seed={cfg.seed}", leave=False, disable=None) as bar:
        run_fitted_q(agent, n, starts, ev.max_steps, log_metrics, ev.metric, progress=bar)
    run.log_metrics(n, {"final_n_active_rv": float(agent.target.n_active()), "final_n_basis": float(len(practised.basis))})
    run.log_model("target", agent.model)
    # start_states: the evaluation's start states, or its reset seeds for an env with seeded starts
    run.log_npz("evaluation", start_states=starts, bounds=np.asarray(agent.inputs.bounds),
                action_values=agent.inputs.action_values)


def run(cfg: DictConfig, run) -> None:
    """An fRVM-RL arm (``agent.kind: frvm_rl``) practises first; the others are chapter 4's jobs."""
    if cfg.agent.kind == "frvm_rl":
        run_frvm_rl_job(cfg, run)
    else:
        run_minibatch_job(cfg, run)


# --------------------------------------------------------------------------------------
# The report
# --------------------------------------------------------------------------------------
def first_reach(curve, level: float, window: int, below: bool = True) -> int:
    """The first minibatch m (the curve's index 0 is step 0, the untrained agent) whose
    evaluations m .. m + window − 1 average at most (``below``) or at least ``level``; if none,
    the number of minibatches + 1 (never, within the run)."""
    values = np.asarray(curve, dtype=float)[1:]
    n = len(values)
    window = max(1, min(window, n))
    means = np.convolve(values, np.ones(window) / window, mode="valid")  # means[i]: minibatches i+1 .. i+window
    hits = np.flatnonzero(means <= level if below else means >= level)
    return int(hits[0]) + 1 if len(hits) else n + 1


def final_level(curve, end: int = END) -> float:
    """A curve's mean over its last ``end`` minibatches."""
    values = np.asarray(curve, dtype=float)[1:]
    return float(values[-min(end, len(values)):].mean())


def practice_summary(runs, arm: str = "frvm", label: Optional[str] = None) -> str:
    """The practice diagnostics of the runs of ``arm`` (their step-0 ``practice_*`` metrics),
    as Markdown lines: basis sizes, RVs per state dimension, the fits' RMSE, variances and log
    evidence, the shares inside the env's bounds, and the active bases at the end."""
    frame = runs.of_arm(arm)
    if frame.empty or "metrics.practice_n_basis" not in frame:
        return ""

    def col(name):
        key = f"metrics.{name}"
        return frame[key].to_numpy(float) if key in frame else None

    # the state dimensions of this arm's env (another arm's env may have more: NaN here)
    dims = sorted({int(c.rsplit("_", 1)[-1]) for c in frame.columns
                   if c.startswith("metrics.practice_rmse_") and frame[c].notna().any()})
    n_basis = col("practice_n_basis")
    rows = [f"- Practice ({label or LABELS.get(arm, arm)}, {len(frame)} runs; L = {runs.param('agent.practice.n_samples', arm)} "
            f"{runs.param('agent.practice.mode', arm)} samples, targets `{runs.param('agent.practice.target', arm)}`, "
            f"γ_k = {runs.param('agent.practice.gamma', arm)}): fixed basis of {n_basis.mean():.1f} bases "
            f"(runs {n_basis.min():.0f}–{n_basis.max():.0f}; {col('practice_n_rv_sum').mean():.1f} RVs over the "
            f"{len(dims)} state dimensions before de-duplication)."]
    if len(dims) > MAX_LISTED_DIMS:  # CarRacing's 144 pixel features: the per-dimension rows stay in MLflow
        rows.append(f"  - per state dimension: the {len(dims)} dimensions' diagnostics are the runs' "
                    f"`practice_*_<d>` metrics in MLflow (not listed)")
        dims = []
    for d in dims:
        parts = []
        for name, label in (("n_rv", "RVs"), ("rmse", "RMSE"), ("target_var", "var(z)"), ("noise_var", "1/β"),
                            ("pred_var", "mean predictive variance"), ("log_evidence", "log evidence")):
            values = col(f"practice_{name}_{d}")
            if values is not None:
                parts.append(f"{label} {np.mean(values):.4g}")
        converged = col(f"practice_converged_{d}")
        if converged is not None:
            parts.append(f"fits stopped by the {runs.param('agent.practice.max_iter', arm)}-iteration cap "
                         f"{100 * (1 - np.mean(converged)):.0f}%")
        rows.append(f"  - state dimension {d}: " + ", ".join(parts) + " (means over runs)")
    inside, basis_in = col("practice_states_in_env_bounds"), col("practice_basis_in_env_bounds")
    if inside is not None and basis_in is not None:
        rows.append(f"- Practice states inside the env's state bounds: {100 * inside.mean():.1f}%; bases inside them: "
                    f"{100 * basis_in.mean():.1f}% (a basis outside them is a feature of states the agent never visits).")
    active = col("final_n_active_rv")
    if active is not None:
        rows.append(f"- Active bases (|w| > {ACTIVE_TEXT}) after RL: {active.mean():.1f} of {n_basis.mean():.1f} "
                    f"(runs {active.min():.0f}–{active.max():.0f}).")
    return "\n".join(rows)


HISTORY_KEYS = ["n_rv", "n_active_rv", "accepted", "train_rmse", "diverged"] + FIT_KEYS


def divergence_note(runs, history, arm: str = "frvm") -> str:
    """A line on the fits of ``arm``: the runs whose training RMSE on its Bellman targets ever
    exceeded 1/(1 − γ), the largest |Q| with rewards in [−1, 1] (so the targets, and Q, had
    left every possible value), and the first minibatch it did so in each; and the runs whose
    targets passed the agent's divergence bound (learning stopped, :mod:`sbrl.agents.fitted_q`)."""
    from sbrl.report import curves_by_arm

    rmse = curves_by_arm(history, "train_rmse").get(arm)
    if rmse is None:
        return ""
    bound = max(abs(r) for r in REWARD_RANGE) / (1.0 - float(runs.param("agent.discount", arm, default="0")))
    steps, values = rmse
    first = [int(steps[np.flatnonzero(row > bound)[0]]) if (row > bound).any() else None for row in values]
    hit = [f for f in first if f is not None]
    stopped = curves_by_arm(history, "diverged").get(arm)
    stop_at = []
    if stopped is not None:
        stop_at = [int(stopped[0][np.flatnonzero(row > 0)[0]]) for row in stopped[1] if (row > 0).any()]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a column of stopped runs only: NaN
        first_rmse, last_rmse = np.nanmedian(values[:, 0]), np.nanmedian(values[:, -1])
    return (f"- {LABELS.get(arm, arm)}'s fits: training RMSE on the Bellman targets above 1/(1 − γ) = {bound:g} (no Q "
            f"with rewards in [{REWARD_RANGE[0]:g}, {REWARD_RANGE[1]:g}] is that large: the Q values diverged) in "
            f"{len(hit)} of {len(first)} runs"
            + (f", first at minibatch {', '.join(map(str, hit))}" if hit else "")
            + f"; median RMSE at the first minibatch {first_rmse:.3g}, at the last {last_rmse:.3g} (over the runs still "
            f"learning; NaN: none)"
            + (f"; targets beyond the divergence bound (10⁶ × max|r|/(1 − γ)): learning stopped at minibatch "
               f"{', '.join(map(str, stop_at))} in {len(stop_at)} runs" if stop_at else "") + ".")


def plot_curves(ax, curves, arms=ARMS) -> None:
    """Each arm's mean curve with its 95% bootstrap band, and its interquartile mean dashed."""
    from sbrl.report import plot_band

    for arm in arms:
        if arm in curves:
            plot_band(ax, *curves[arm], label=f"{LABELS[arm]} mean", color=COLORS[arm])
            plot_iqm(ax, *curves[arm], label=f"{LABELS[arm]} IQM", color=COLORS[arm])


def frozen_after_stop(history, key: str, arm: str = "frvm"):
    """(steps, runs × steps) of ``key`` for ``arm`` over every minibatch: a run whose learning
    stopped (fitted-Q divergence) logs no bases from then on, and its target FA — so its
    bases — stays as it was, so its last value is carried forward to the runs' last minibatch."""
    frame = history[(history["arm"] == arm) & (history["key"] == key)]
    last = int(history[history["arm"] == arm]["step"].max())
    table = frame.pivot_table(index="seed", columns="step", values="value")
    table = table.reindex(columns=range(int(table.columns.min()), last + 1)).ffill(axis=1)
    return table.columns.to_numpy(), table.to_numpy()


def plot_bases(ax, history) -> None:
    """The bases over the run: RVM-RL's RVs and GPTD's dictionary (``n_rv``), fRVM-RL's
    active bases (``n_active_rv``) and its fixed basis (``n_rv``, dotted)."""
    from sbrl.report import curves_by_arm, plot_band

    n_rv, active = curves_by_arm(history, "n_rv"), curves_by_arm(history, "n_active_rv")
    for key, curves in (("n_rv", n_rv), ("n_active_rv", active)):
        if "frvm" in curves:
            curves["frvm"] = frozen_after_stop(history, key)
    for arm in ("rvm", "gptd"):
        if arm in n_rv:
            plot_band(ax, *n_rv[arm], label=LABELS[arm], color=COLORS[arm])
    if "frvm" in active:
        plot_band(ax, *active["frvm"], label=f"{LABELS['frvm']}: active |w| > {ACTIVE_TEXT}", color=COLORS["frvm"])
    if "frvm" in n_rv:
        steps, values = n_rv["frvm"]
        ax.plot(steps, values.mean(axis=0), color=COLORS["frvm"], linestyle=":", label=f"{LABELS['frvm']}: basis")
    ax.set_xlabel("minibatch")
    ax.set_ylabel("number of bases")
    ax.legend(fontsize=7)


def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import PaperNotes, Rendered, curves_by_arm

    history = runs.metric_history(["steps"] + HISTORY_KEYS)
    curves = curves_by_arm(history, "steps")
    # the curves above the bases, one column: readable at a page's width
    fig, (ax, ax_rv) = plt.subplots(2, 1, figsize=(9, 7.6), gridspec_kw={"height_ratios": [2, 1]})
    plot_curves(ax, curves)
    ax.set_xlabel(minibatch_xlabel(runs))
    ax.set_ylabel("steps to reach the goal (greedy)")
    ax.set_title(f"fig-6.3: mountain car with practice ({runs.profile}, {len(runs)} runs): mean with 95% bootstrap "
                 f"band;\ndashed: interquartile mean over runs (steps capped at {runs.param('evaluation.max_steps')})",
                 fontsize=10)
    ax.legend(fontsize=8, ncol=2)
    data, notes = finish(fig, ax_rv, runs, history, curves)
    paper_notes = PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS, commits=PAPER_NOTES_COMMITS)
    return Rendered(figure=fig, data=data, claims=claims(runs, curves), notes=notes, paper_notes=paper_notes)


def finish(fig, ax_rv, runs, history, curves):
    """What fig-6.3's and fig-6.4's reports share after their curves: the bases panel, the
    layout, the data frame and the notes on the runs. Returns ``(data, notes)``."""
    plot_bases(ax_rv, history)
    fig.tight_layout()
    data = history.pivot_table(index=["arm", "seed", "step"], columns="key", values="value").reset_index()
    notes = "\n".join(["## These runs", "", practice_summary(runs), divergence_note(runs, history),
                       protocol_line(runs, curves)])
    return data, notes


def protocol_line(runs, curves) -> str:
    from sbrl.report import counted

    per_arm = [f"{LABELS.get(a, a)} {runs.param('agent.n_minibatches', a)}" for a in ARMS if a in curves]
    return (f"- Minibatches per run: {', '.join(per_arm)}, of {runs.param('agent.samples_per_minibatch')} samples; "
            f"discount {runs.param('agent.discount')}. After every minibatch, greedy episodes from "
            f"{counted(runs.param('evaluation.n_start_states'), 'fixed start state')}, at most "
            f"{runs.param('evaluation.max_steps')} steps each.")


def claims(runs, curves):
    from sbrl.report import Claim, Evidence
    from sbrl.report.verdicts import margins

    out = []
    frvm = runs.of_arm("frvm")
    lo, hi = RV_RANGE
    if not frvm.empty and "metrics.practice_n_basis" in frvm:
        n_basis = frvm["metrics.practice_n_basis"].to_numpy(float)
        out.append(Claim(
            "C-6.3-practice-rvs", "practice yields a small basis: 12–18 RVs over 10 practices",
            f"{n_basis.mean():.1f} bases (runs {n_basis.min():.0f}–{n_basis.max():.0f})",
            evidence=Evidence(
                # "10 repetitions of the generation of 1000 practice samples result in different numbers of
                # RVs, ranging from 12 to 18" (§6.3.1, p. 91): the mean basis size inside that range
                statistic=f"the smaller margin, in bases, of the mean over runs of the practised basis size (the "
                          f"union of the per-dimension RVs) inside [{lo}, {hi}]",
                samples=(n_basis,), fn=lambda b: margins((b.mean(), ">=", lo), (b.mean(), "<=", hi))),
            note=f"runs inside [{lo}, {hi}]: {int(((n_basis >= lo) & (n_basis <= hi)).sum())} of {len(n_basis)}; "
                 f"basis sizes {', '.join(f'{v:.0f}' for v in n_basis)}"))
    else:
        out.append(Claim("C-6.3-practice-rvs", "practice yields 12–18 RVs", "needs the frvm arm"))

    if all(a in curves for a in ("frvm", "rvm")):
        f, r = curves["frvm"][1], curves["rvm"][1]
        n = min(f.shape[1], r.shape[1]) - 1
        window, end = min(WINDOW, n), min(END, n)

        def converged_at(fc, rc):
            level = (1 + TOL) * max(final_level(fc, end), final_level(rc, end))
            return first_reach(fc, level, window), first_reach(rc, level, window), level

        def gap(t_frvm, t_rvm):
            return float(t_rvm - t_frvm)

        t_f, t_r, level = converged_at(f.mean(axis=0), r.mean(axis=0))
        # "fRVM-RL with practice converges to good performance with 100 fewer mini-batches than the
        # previously best performing algorithm, RVM-RL" (§6.3.1, pp. 92-93), on the mean curves
        faster = Evidence(
            statistic=f"on the mean curves over runs: the first minibatch from which the next {window} evaluations "
                      f"average at most {1 + TOL:g} × the worse of the two arms' final levels (mean of the last "
                      f"{end}); RVM-RL's − fRVM-RL's, in minibatches",
            samples=(f[:, : n + 1], r[:, : n + 1]),
            fn=lambda fc, rc: gap(*converged_at(fc.mean(axis=0), rc.mean(axis=0))[:2]))
        out.append(Claim(
            "C-6.3-faster", "fRVM-RL converges about 100 minibatches before RVM-RL",
            f"level {level:.1f} steps reached at minibatch {t_f} by fRVM-RL, {t_r} by RVM-RL "
            f"(final levels {final_level(f.mean(axis=0), end):.1f} and {final_level(r.mean(axis=0), end):.1f})",
            evidence=faster,
            note=f"per run, minibatch reaching the same level: fRVM-RL "
                 f"{', '.join(str(first_reach(c, level, window)) for c in f)}; RVM-RL "
                 f"{', '.join(str(first_reach(c, level, window)) for c in r)} ({n + 1}: never)"))
    else:
        out.append(Claim("C-6.3-faster", "fRVM-RL converges about 100 minibatches before RVM-RL",
                         "needs the frvm and rvm arms"))

    if all(a in curves for a in ARMS):
        k = min(START, min(curves[a][1].shape[1] for a in ARMS) - 1)
        early = {a: curves[a][1][:, 1: k + 1].mean(axis=1) for a in ARMS}  # per run: mean steps, minibatches 1..k

        def spread(*arms):
            means = [x.mean() for x in arms]
            return (max(means) - min(means)) / max(max(means), 1e-12)

        out.append(Claim(
            "C-6.3-no-jumpstart", "the starting points of the curves are not different (no jump start)",
            "; ".join(f"{LABELS[a]} {early[a].mean():.0f}" for a in ARMS) + f" steps (minibatches 1–{k})",
            evidence=Evidence(
                # "Since we start ε = 1, we observe that the starting points of the curves are not different"
                # (§6.3.1, p. 92): the early levels of the four arms within a small relative spread
                statistic=f"each run's mean steps over minibatches 1–{k}; over the four arms' means over runs, "
                          "(max − min) / max",
                samples=tuple(early[a] for a in ARMS), fn=spread),
            note="step 0 (before any minibatch): " + "; ".join(
                f"{LABELS[a]} {curves[a][1][:, 0].mean():.0f}" for a in ARMS)))
    else:
        out.append(Claim("C-6.3-no-jumpstart", "the starting points of the curves are not different",
                         "needs the frvm, rvm, nn and gptd arms"))
    return out
