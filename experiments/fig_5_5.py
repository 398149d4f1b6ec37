"""Octopus arm, one goal: RVM-RL with one RVM, relevant experience replay and RV sampling
(Figure 5.5, section 5.3), against the network with gradient action search.

The agent is :class:`sbrl.agents.replay_rvm.ReplayRVMAgent` (§5.2.1): one fit per episode on
the episode's samples plus the replayed snapshot memory, the fit's weights blended into the
one RVM with c = 0.6, greedy actions by the arm's search (:mod:`sbrl.action_search`):

- ``rv_sampling`` — the dissertation's: argmax of Q(s, a) over the distinct actions of the
  current RVs (eq. 5.2); uniform random actions with probability ε;
- ``nn_gradient`` — the comparison the text makes ("comparable to our previous continuous
  action search with neural networks [57]"): a 20-20 tanh network on [s, a] trained by SCG,
  its greedy action found by SCG on ∂Q/∂a (§5.1.1) from the previous action;
- ``rv_gradient`` — §5.4's proposal: gradient search on the RVM from every RV action.

Each episode logs its steps, its total reward, the RV count and the distinct RV actions, and
the time per action selection (C-5.5-cheap-search). The final FA is logged (``target.npz``)
for fig-5.6.
"""

from __future__ import annotations

import logging

import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig
from tqdm import tqdm

from experiments._rl import build_heuristics
from sbrl.agents.common import make_env
from sbrl.seeding import child_seed, rng

log = logging.getLogger(__name__)

CLAIMS = ("C-5.5-converges", "C-5.5-reaches-goal", "C-5.5-cheap-search")
LABELS = {"rv_sampling": "RVM-RL, RV sampling (eq. 5.2)", "nn_gradient": "NN, gradient action search (§5.1.1)",
          "rv_gradient": "RVM-RL, gradient search from the RV actions (§5.4)"}
COLORS = {"rv_sampling": "tab:blue", "nn_gradient": "tab:orange", "rv_gradient": "tab:green"}
PAPER_STEPS = 137  # "it finds a good solution to reach the goal in 137 steps" (§5.3)
SETTLED_FROM = 50  # "after 50 episodes of experience the transient curve quickly converges" (§5.3)
WINDOW = 10        # the last episodes that make "the learned policy"

#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = ("the 40 paper runs: RV sampling under the primary and rvm_bias readings (2026-12-16 and 17), "
                    "the network with gradient search and gradient search from the RV actions (2026-12-17)")
PAPER_NOTES_COMMITS = ("c7b0cee", "cf0e637")
PAPER_NOTES = """\
- **RV sampling does not learn the task here.** 5% of the episodes after the 50th reach the
  goal (0.046 [0, 0.107]); 6 of 10 runs never touch it, the other four first at episodes
  35-84 and then in 0-24% of the episodes after the 50th; the last 10 episodes take 944
  steps on average (the text: 137; our best episode 288). Both C-5.5-converges and
  C-5.5-reaches-goal fail under both readings.
- **The RV action set collapses.** Every fit keeps about 100 RVs (the text's 100-iteration
  cap: one basis per iteration) but their actions are 3.1 distinct ones at the end: the greedy
  policy revisits the few actions already in the RVs (eq. 5.2), an exploratory action enters
  the model only if a fit keeps its sample, and none of the kept actions curls the arm to the
  goal. The text's "two core actions" (fig-5.6) reached it; ours are as few, but not those.
- **Searching between the RV actions learns.** The same RVM with gradient search started from
  its 5 best RV actions and the previous action (§5.4's proposal, arm `rv_gradient`) reaches
  the goal in 34% of the episodes after the 50th (RV sampling: 5%), in every run at least
  once (first success at episodes 62-162); 4 of 10 runs end on a policy that reaches the goal
  in 21-37 steps every time (the text's 137), the other six in 0-90% of their last 10.
  The network with SCG action search (`nn_gradient`, the text's comparison) reaches it in 22%
  of the episodes after the 50th, every run from episodes 24-68 on, but no run settles (its
  last 10 episodes: 531-1000 steps). So on our octopus arm the text's order is reversed: RV sampling
  learns least, and the continuous search the text calls costly is what finds the curling
  actions. What the text's RV sampling had that ours lacks we cannot tell from the text; the
  collapse above is where ours stops.
- **C-5.5-cheap-search fails on our implementations, and says more about them than about
  the methods.** Per action after episode 50: RV sampling 0.072 ms (over 3 distinct RV
  actions), the network's SCG search 0.28 ms (20 SCG iterations, compiled:
  `sbrl/action_objectives.py`), RV-started search 0.29 ms: 3.95× [3.63, 4.3], not the ≥ 10×
  of "far faster". The same network search written in numpy takes 8.9 ms per action (make
  bench, `bench/bench_action_search.py`), about 120× RV sampling: against an interpreted
  search, as a Python implementation of the text's era would run it, the claim holds; against
  a compiled one it does not. RV sampling's own cost grows with the distinct RV actions
  (0.53 ms over 100 by `predict`; 0.09 ms factorised, `RVSampling(factorised=True)`, which
  these runs do not use). The text's condition, "comparable learning performance", does not
  hold either: the network learned more (22% vs 5%).
- **The kernel is local in states.** γ_k = 10 on the 118 inputs standardised by the env's
  bounds: in seed 0's final RV-sampling model the median kernel value between two RVs is
  3e-18 and the 99th percentile 0.05, so Q generalises to states close to an RV only. How the
  text scaled its inputs for γ_k = 10 is not said; a width per input dimension
  (γ_k / d = 0.085) is the obvious other reading. A 2-seed pilot of it (`fa.gamma=0.0847`,
  not in this report) learned no better: 0% and 0.7% of the episodes after the 50th reached
  the goal, and the RV actions stayed 100 distinct ones (no collapse, and no success to build
  on either).
- **With the bias (`rvm_bias`) the agent keeps no RV at all**: 0 RVs in every episode of all
  10 runs, so RV sampling never has an action and the arm acts at random throughout; it never
  touches the goal. The bias fits the constant targets of the unsuccessful episodes by itself,
  as the reading's file predicts: the primary reading (no bias) is the one under which the
  text's "it accumulates the RV samples" can happen. (Its C-5.5-cheap-search row compares the
  network's search with drawing a random action: a speed ratio without a search behind it.)
"""


# ----- the job -------------------------------------------------------------------------
def state_action_bounds(env) -> list:
    """[lower, upper] of x = [s, a]: the env's normalisation bounds of the state, then the
    action box (the FA's input standardisation, sbrl.kernels)."""
    s_low, s_high = env.unwrapped.state_bounds
    box = env.action_space
    return [np.concatenate([s_low, box.low]).tolist(), np.concatenate([s_high, box.high]).tolist()]


def build_search(a: DictConfig):
    from sbrl.action_search import GradientSearch, RVSampling, RVStartedGradientSearch

    if a.search == "rv_sampling":
        return RVSampling()
    if a.search == "gradient":
        return GradientSearch(max_iter=int(a.search_iterations), start=str(a.search_start))
    return RVStartedGradientSearch(max_iter=int(a.search_iterations), max_starts=a.search_max_starts)


def build_agent(cfg: DictConfig):
    from sbrl.agents.replay_rvm import ReplayRVMAgent

    a = cfg.agent
    env = make_env(cfg.env)
    overrides = {}
    if "bounds" in cfg.fa and cfg.fa.bounds is None:
        overrides["bounds"] = state_action_bounds(env)
    if "random_state" in cfg.fa:
        overrides["random_state"] = child_seed(cfg.seed, "fa")
    fa = instantiate(cfg.fa, **overrides)
    filter_, blend, transfer = build_heuristics(a)
    return ReplayRVMAgent(
        env=env, fa=fa, search=build_search(a), exploration=instantiate(cfg.exploration),
        filter=filter_, blend=blend, transfer=transfer,
        rng=rng(cfg.seed, "exploration"), env_seed=child_seed(cfg.seed, "env"), gamma=a.discount,
        batch=a.batch, replay_as_initial_basis=a.replay_as_initial_basis, warm_start=a.warm_start,
        max_episode_steps=a.max_episode_steps)


def run(cfg: DictConfig, run) -> None:
    """Learn for ``agent.n_episodes`` episodes; log every episode and the final FA
    (``target.npz``), and for fig-5.6's learning stages the FA after episodes 1, 25, 50, 100
    and the last (``target_ep<e>.npz``: the first episode, "After about 25 episodes", "after
    50 episodes", half of the 200; §5.3)."""
    from sbrl.agents.replay_rvm import run_episodes

    agent = build_agent(cfg)
    n = int(cfg.agent.n_episodes)
    stages = {1, 25, 50, 100, n}

    def log_episode(episode: int, metrics) -> None:
        run.log_metrics(episode, metrics)
        if episode in stages and agent.q is not None:
            run.log_model(f"target_ep{episode}", agent.q)

    with tqdm(total=n, desc=f"{cfg.figure} {cfg.arm} seed={cfg.seed}", leave=False, disable=None) as bar:
        history = run_episodes(agent, n, log_episode, progress=bar)
    if agent.q is not None:
        run.log_model("target", agent.q)
    steps = [h["steps"] for h in history]
    log.info("%s seed=%d: last %d episodes %.1f steps (reached %d of them)", cfg.arm, cfg.seed, min(WINDOW, n),
             np.mean(steps[-WINDOW:]), int(sum(h["reached_goal"] for h in history[-WINDOW:])))


# ----- the report ----------------------------------------------------------------------
def threshold(claim_id: str) -> float:
    from sbrl.report.verdicts import threshold_value

    return threshold_value(claim_id)


def per_run(history, arm: str, key: str) -> np.ndarray:
    """(runs, episodes) of one metric of one arm, episodes 1..n (runs cut to common length)."""
    from sbrl.report import curves_by_arm

    curves = curves_by_arm(history[history.arm == arm], key)
    return curves[arm][1] if arm in curves else np.zeros((0, 0))


def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import Claim, Evidence, PaperNotes, Rendered

    keys = ["steps", "total_reward", "reached_goal", "n_rv", "n_rv_actions", "time_action_selection_per_step",
            "time_fit", "time_targets", "accepted"]
    history = runs.metric_history(keys)
    arms = [a for a in LABELS if a in set(history.arm)]
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 4.6))
    for ax, key, ylabel in ((axes[0], "steps", "steps per episode"), (axes[1], "total_reward", "total reward")):
        for arm in arms:
            v = per_run(history, arm, key)
            x = np.arange(1, v.shape[1] + 1)
            ax.plot(x, v.mean(axis=0), color=COLORS[arm], label=f"{LABELS[arm]}: mean")
            ax.fill_between(x, v.min(axis=0), v.max(axis=0), color=COLORS[arm], alpha=0.15, linewidth=0,
                            label="min–max over runs")
        ax.set_xlabel("episode")
        ax.set_ylabel(ylabel)
    axes[0].axhline(PAPER_STEPS, color="grey", linestyle=":", linewidth=1, label=f"dissertation: {PAPER_STEPS} steps")
    # the legend below the panels, where it hides no curve
    fig.legend(*axes[0].get_legend_handles_labels(), fontsize=8, loc="lower center", ncol=2, frameon=False)
    fig.suptitle(f"fig-5.5: octopus arm, goal (4, 2) ({runs.profile}, {len(runs)} runs): mean with the min–max band "
                 "(as the text draws it)", fontsize=10)
    fig.tight_layout(rect=(0, 0.17, 1, 1))
    data = history.pivot_table(index=["arm", "seed", "step"], columns="key", values="value").reset_index()

    paper_notes = PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS, commits=PAPER_NOTES_COMMITS)
    if "rv_sampling" not in arms:
        return Rendered(fig, data, [Claim(c, "", "needs the rv_sampling arm") for c in CLAIMS], paper_notes=paper_notes)
    reached = per_run(history, "rv_sampling", "reached_goal")
    steps = per_run(history, "rv_sampling", "steps")
    n_ep = reached.shape[1]
    start = min(SETTLED_FROM, max(n_ep - 1, 0))
    w = min(WINDOW, n_ep)
    settled = reached[:, start:].mean(axis=1)  # share of episodes after 50 that reach the goal
    final_reach = reached[:, -w:].mean(axis=1)
    final_steps = steps[:, -w:].mean(axis=1)
    converges = Evidence(
        statistic=f"each run's share of episodes {start + 1}-{n_ep} that reach the goal; mean over RV-sampling runs",
        samples=(settled,), fn=lambda s: s.mean())
    reaches = Evidence(
        statistic=f"each run's share of its last {w} episodes that reach the goal; mean over RV-sampling runs",
        samples=(final_reach,), fn=lambda s: s.mean())
    claims = [
        Claim("C-5.5-converges", "the step and reward curves settle after about 50 episodes",
              f"{settled.mean():.2f} of episodes {start + 1}-{n_ep} reach the goal (runs: "
              f"{', '.join(f'{x:.2f}' for x in np.sort(settled))})", evidence=converges),
        Claim("C-5.5-reaches-goal", f"the learned policy reaches the goal ({PAPER_STEPS} steps)",
              f"last {w} episodes: {final_reach.mean():.2f} reach the goal, {final_steps.mean():.0f} steps "
              f"(best run {final_steps.min():.0f})", evidence=reaches,
              note=f"steps per episode over the last {w}, per run: {', '.join(f'{x:.0f}' for x in final_steps)}"),
    ]
    t_rv = selection_time(history, "rv_sampling", start)
    if "nn_gradient" in arms:
        t_nn = selection_time(history, "nn_gradient", start)
        nn_steps = per_run(history, "nn_gradient", "steps")[:, -w:].mean(axis=1)
        cheap = Evidence(
            statistic=f"each run's median over episodes {start + 1}-{n_ep} of the time per action selection; mean "
                      "over NN gradient-search runs / mean over RV-sampling runs",
            samples=(t_nn, t_rv), fn=lambda nn, rv: nn.mean() / rv.mean())
        claims.append(Claim(
            "C-5.5-cheap-search", "RV sampling selects actions far faster than NN gradient search, at comparable "
            "learning performance",
            f"{1e3 * t_rv.mean():.2f} ms (RV sampling) vs {1e3 * t_nn.mean():.2f} ms (NN gradient search) per action; "
            f"last {w} episodes {final_steps.mean():.0f} vs {nn_steps.mean():.0f} steps",
            evidence=cheap,
            note="the interval decides the speed ratio; the learning performance beside it is the text's "
                 "condition, read from the steps"))
    else:
        claims.append(Claim("C-5.5-cheap-search", "", "needs the nn_gradient arm"))
    return Rendered(figure=fig, data=data, claims=claims, notes=arm_notes(history, arms), paper_notes=paper_notes)


def selection_time(history, arm: str, start: int) -> np.ndarray:
    """Each run's median, over its episodes after ``start``, of the time per action selection:
    ε is small there (0.1 → 0.01), so nearly every selection is the search's, and the median
    leaves out the one episode that compiles the search (numba, a few seconds per process)."""
    return np.median(per_run(history, arm, "time_action_selection_per_step")[:, start:], axis=1)


def arm_notes(history, arms) -> str:
    n_ep = per_run(history, arms[0], "steps").shape[1]
    start = min(SETTLED_FROM, max(n_ep - 1, 0))
    lines = ["## Per arm", "",
             f"| arm | runs | reached, episodes {start + 1}-{n_ep} | last-{min(WINDOW, n_ep)} steps | reached (last "
             f"{min(WINDOW, n_ep)}) | RVs at the end "
             f"| distinct RV actions | ms per action selection (median, episodes {start + 1}-) | s per fit "
             "| s per Bellman max |", "|---|---|---|---|---|---|---|---|---|---|"]
    for arm in arms:
        steps = per_run(history, arm, "steps")
        w = min(WINDOW, steps.shape[1])
        reached = per_run(history, arm, "reached_goal")
        n_rv = per_run(history, arm, "n_rv")
        n_act = per_run(history, arm, "n_rv_actions")
        t_fit = per_run(history, arm, "time_fit")
        t_targets = per_run(history, arm, "time_targets")
        rv = f"{n_rv[:, -1].mean():.1f}" if n_rv.size else "–"
        act = f"{n_act[:, -1].mean():.1f}" if n_act.size else "–"
        lines.append(f"| {arm} | {steps.shape[0]} | {reached[:, start:].mean():.3f} | {steps[:, -w:].mean():.0f} | "
                     f"{reached[:, -w:].mean():.2f} | {rv} | {act} | {1e3 * selection_time(history, arm, start).mean():.3f} "
                     f"| {t_fit.mean():.2f} | {t_targets.mean():.2f} |")
    return "\n".join(lines)
