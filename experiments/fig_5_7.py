"""Octopus arm, goal alternating (4, 2) / (4, −2), from the RVs of two single-goal tasks (Figure 5.7).

Section 5.3: RVM-RL with RV sampling, starting from the relevance vectors of two single-goal tasks.

"We train for two goals separately, one with (4, −2) and the other with (4, 2). After finding
near-optimal policies from two tasks, an agent learns two curling actions toward the different
goal directions. After that, we transfer the learned relevance vectors to tackle the changing
goal problem. In this problem, we added goal position in the state input along with state and
action." One job (one seed) runs the whole protocol:

1. **the tasks** — for each goal of ``agent.transfer_tasks`` a fig-5.5 agent (one RVM,
   relevant experience replay, RV sampling, the same parameters: "we used the same parameters
   that we used for the previous single goal experiment") learns that goal alone for
   ``agent.task_episodes`` episodes, the goal already in its input (``goal_in_obs``: constant
   within a task, so its kernel factor is 1 and the task learns exactly as fig-5.5's agent);
   each task has its own seed (``child_seed(seed, "task<i>")``) and logs its episodes as
   ``task<i>_<metric>``;
2. **the transfer** — :func:`sbrl.agents.replay_rvm.merge_transferred`: the union of the
   tasks' final RVs with their weights, and of their snapshot memories (replayed with the
   first batch); logged as ``transferred.npz``;
3. **the alternating run** — the goal switches every episode ((4, 2) first), x = [s, g, a] with
   the product kernel k_s·k_g·k_a (§5.2.3; one γ_k = 10 on the standardised inputs, so the
   RBF on the concatenation), ε again 1 → 0.01 over its episodes ("after 20 episodes of
   oscillation with random exploration (large ε)"); each episode logs the fig-5.5 metrics and
   its goal (``goal_y``); the final FA is ``target.npz``.

Choices where the text is silent: the tasks and the alternating run have fig-5.5's 200
episodes each; the goal enters the input standardised like the arm's positions (the env's
normalisation bounds, x in [−2, 14], y in [−8, 8], by sbrl's standardisation √12/(upper −
lower) per unit). The two goals' kernel factor is then exp(−γ_k (4 · √12/16)²) = exp(−7.5),
about 5e-4 (:func:`goal_kernel_factor` computes it with sbrl's own RBFKernel, and the report
prints it): the goal input nearly separates the two goals, so an RV learned for one goal
adds almost nothing to Q at the other, and the transferred model holds two nearly separate
policies. Scaling by the two goals' own range (y in [−2, 2])
would separate them completely (exp(−120)). The transferred model is the plain union of
the two tasks' RVs (no basis is shared: their goal columns differ).

C-5.7-transfer ("it quickly discovers good continuous actions and a near-optimal policy that
reaches the goals quickly") is read as the policy reaching both goals at the end: each run's
value is the smaller, over the two goals, of the share of its last :data:`WINDOW` episodes
with that goal that reach it; the mean over runs, against the threshold in CATALOGUE.md
(the same 0.9 as C-5.5-reaches-goal).
"""

from __future__ import annotations

import logging

import numpy as np
from omegaconf import DictConfig, OmegaConf, open_dict
from tqdm import tqdm

from experiments.fig_5_5 import build_agent, per_run
from sbrl.seeding import child_seed

log = logging.getLogger(__name__)

CLAIMS = ("C-5.7-transfer",)
OSCILLATION = 20  # "after 20 episodes of oscillation with random exploration" (§5.3)
WINDOW = 10       # the last episodes that make "the policy" (5 per goal)
TASK_COLORS = ("tab:purple", "tab:brown")

#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = "the 20 paper runs (two single-goal tasks and the alternating run each) of 2026-12-16/17"
PAPER_NOTES_COMMITS = ("e54e753",)
PAPER_NOTES = """\
- **The transfer has nothing to transfer for (4, −2).** The text starts from "near-optimal
  policies from two tasks"; ours are not. Task 1 (goal (4, 2), fig-5.5's agent) reached its
  goal in 61 of its 4000 episodes, in 5 of 20 runs (7% of the last 10 episodes); task 2 (goal
  (4, −2)) **never**, in any episode of any run, and ended with 100 RVs whose actions never
  curled the arm down to it.
- **The alternating run reaches (4, 2) only, where task 1 had.** 226 successful episodes, all
  with the goal (4, 2), in 4 runs (2 of them in every one of their last 5 (4, 2) episodes);
  none with (4, −2). C-5.7-transfer fails: 0 [0, 0] against 0.9 on each run's worse goal.
- **Why (4, −2) is harder here.** Not an unreachable goal: holding a full ventral contraction
  touches (4, −2) after 157 steps. But exploration cannot find it: 30 episodes of uniformly
  random activations (ε = 1) touch neither goal (the arm's lowest node stays above y = −0.6),
  and of 40 random activation vectors each held for a whole episode 4 reach (4, 2) and none
  (4, −2) (a pilot outside these runs, seed 0 start). RV sampling (eq. 5.2) only revisits
  the actions already stored, so a task whose goal no early action touches has no success to
  build on, as in fig-5.5.
- The goal kernel (the goal standardised like the arm's positions; its factor between the two
  goals is in the notes above, computed from the code) cannot change this verdict: the
  (4, −2) task has no policy to carry over. The other scaling (the goals' own range) was not
  run.
"""


# ----- the job -------------------------------------------------------------------------
def task_config(cfg: DictConfig, i: int, goal) -> DictConfig:
    """The config of task i: fig-5.5's agent on the one goal (in the input), its own seed,
    ``agent.task_episodes`` episodes and the ε schedule over them."""
    task = OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))
    n = int(cfg.agent.task_episodes or cfg.agent.n_episodes)
    with open_dict(task):
        task.seed = child_seed(int(cfg.seed), f"task{i}")
        task.env.kwargs.goals = [list(map(float, goal))]
        task.env.kwargs.goal_in_obs = True
        task.agent.n_episodes = n
        task.agent.transfer_tasks = None
        task.exploration.steps = n
    return task


def learn(agent, n: int, log_episode, desc: str):
    from sbrl.agents.replay_rvm import run_episodes

    with tqdm(total=n, desc=desc, leave=False, disable=None) as bar:
        return run_episodes(agent, n, log_episode, progress=bar)


def run(cfg: DictConfig, run) -> None:
    """The tasks, the transfer, the alternating run (module docstring); every episode logged."""
    if not cfg.agent.transfer_tasks:
        raise ValueError("fig-5.7 needs agent.transfer_tasks (the goals of the single-goal tasks)")
    tasks = []
    for i, goal in enumerate(cfg.agent.transfer_tasks, start=1):
        tcfg = task_config(cfg, i, goal)
        agent = build_agent(tcfg)

        def log_task(episode, metrics, i=i, agent=agent):
            metrics = {**metrics, "goal_y": float(agent.env.goal[1])}
            run.log_metrics(episode, {f"task{i}_{k}": v for k, v in metrics.items()})

        history = learn(agent, int(tcfg.agent.n_episodes), log_task, f"{cfg.figure} task {i} seed={cfg.seed}")
        run.log_model(f"task{i}_target", agent.q)
        log.info("task %d, goal %s, seed=%d: last %d episodes reached the goal %d times", i, list(goal), cfg.seed,
                 min(WINDOW, len(history)), int(sum(h["reached_goal"] for h in history[-WINDOW:])))
        tasks.append(agent)

    from sbrl.agents.replay_rvm import merge_transferred

    agent = build_agent(cfg)
    q, memory = merge_transferred(tasks)
    agent.start_from(q, memory)
    run.log_model("transferred", q)

    def log_episode(episode, metrics):
        run.log_metrics(episode, {**metrics, "goal_y": float(agent.env.goal[1])})

    history = learn(agent, int(cfg.agent.n_episodes), log_episode, f"{cfg.figure} alternating seed={cfg.seed}")
    run.log_model("target", agent.q)
    log.info("alternating, seed=%d: last %d episodes reached their goal %d times", cfg.seed, min(WINDOW, len(history)),
             int(sum(h["reached_goal"] for h in history[-WINDOW:])))


# ----- the report ----------------------------------------------------------------------
def goal_bounds(goals) -> tuple:
    """(lower, upper) of the goal's two input columns: the octopus env's own normalisation
    bounds for the appended goal (those of the arm's positions), as the agent's kernel gets
    them (:func:`experiments.fig_5_5.state_action_bounds`)."""
    from sbrl.envs.octopus_arm import OctopusArmEnv

    low, high = OctopusArmEnv(goals=goals, goal_in_obs=True).state_bounds
    return tuple(low[-2:]), tuple(high[-2:])


def goal_kernel_factor(goals, gamma: float, bounds=None) -> float:
    """The factor k_g(g1, g2) the goal columns put on the kernel between a sample with the first
    goal and one with the second, the rest of the two inputs equal: sbrl's RBFKernel of width
    ``gamma`` on the goals standardised by ``bounds`` (default: the env's, :func:`goal_bounds`).
    With ``bounds="goals"`` the goals are standardised by their own range, a column where they
    agree left out (it adds nothing to the distance)."""
    from sbrl.kernels import RBFKernel

    g = np.asarray(goals, dtype=float)[:2]
    if bounds == "goals":
        differ = g.max(axis=0) > g.min(axis=0)
        g = g[:, differ]
        bounds = (tuple(g.min(axis=0)), tuple(g.max(axis=0)))
    elif bounds is None:
        bounds = goal_bounds(goals)
    return float(RBFKernel(gamma=gamma, bounds=bounds)(g[:1], g[1:])[0, 0])


def configured_goals(runs) -> list:
    """The (x, y) goals of the runs' env config, in the order the episodes take them; [] if
    the config is not logged."""
    import json

    try:
        return [(float(x), float(y)) for x, y in json.loads(runs.param("env.kwargs.goals"))]
    except (TypeError, ValueError):
        return []


def goal_names(runs):
    """y → "(x, y)", the goal a run's logged ``goal_y`` stands for (x as "x" if the runs'
    config is not logged)."""
    by_y = {y: x for x, y in configured_goals(runs)}
    return lambda y: f"({by_y[float(y)]:g}, {float(y):g})" if float(y) in by_y else f"(x, {float(y):g})"


def goal_kernel_notes(runs) -> str:
    """The goal kernel's factor between the run's two goals, computed from the code (the
    env's bounds and sbrl's kernel) and the runs' logged γ_k and goals."""
    import json

    try:
        goals = json.loads(runs.param("env.kwargs.goals"))
        gamma = float(runs.param("fa.gamma"))
    except (TypeError, ValueError):
        return ""
    if len(goals) < 2:
        return ""
    (lo, hi), labels = goal_bounds(goals), [f"({x:g}, {y:g})" for x, y in goals[:2]]
    primary, own = goal_kernel_factor(goals, gamma), goal_kernel_factor(goals, gamma, bounds="goals")
    return (f"The goal in the input: standardised by the env's bounds (x in [{lo[0]:g}, {hi[0]:g}], "
            f"y in [{lo[1]:g}, {hi[1]:g}]), the kernel (γ_k = {gamma:g}) between a sample with goal {labels[0]} "
            f"and one with goal {labels[1]}, the state and action equal, is {primary:.2g} of its value "
            f"for the same goal: an RV learned for one goal adds almost nothing to Q at the other. "
            f"Standardised by the two goals' own range instead, the factor would be {own:.2g} (not run).")


def per_goal_share(reached: np.ndarray, goal_y: np.ndarray, episodes: slice) -> np.ndarray:
    """(runs, goals): each run's share of the episodes in ``episodes`` with each goal (by its y,
    in increasing order) that reach it; NaN where a run has no such episode."""
    r, g = reached[:, episodes], goal_y[:, episodes]
    goals = np.unique(goal_y)
    out = np.full((len(reached), len(goals)), np.nan)
    for j, y in enumerate(goals):
        mask = g == y
        with np.errstate(invalid="ignore"):
            out[:, j] = np.where(mask.any(axis=1), (r * mask).sum(axis=1) / np.maximum(mask.sum(axis=1), 1), np.nan)
    return out


def report(runs):
    import matplotlib.pyplot as plt

    from sbrl.report import Claim, Evidence, PaperNotes, Rendered

    n_tasks = 2
    task_keys = [f"task{i}_{k}" for i in range(1, n_tasks + 1) for k in ("total_reward", "reached_goal", "steps", "n_rv", "goal_y")]
    keys = ["steps", "total_reward", "reached_goal", "goal_y", "n_rv", "n_rv_actions",
            "time_action_selection_per_step"] + task_keys
    history = runs.metric_history(keys)
    arm = "rv_sampling"
    reward = per_run(history, arm, "total_reward")
    reached = per_run(history, arm, "reached_goal")
    goal_y = per_run(history, arm, "goal_y")
    n_runs, n_ep = reward.shape
    goal_name = goal_names(runs)
    # the text's figure (the alternating run) across the top, the source tasks and the runs
    # reaching each goal below: readable at a page's width
    fig = plt.figure(figsize=(10, 7.2))
    layout = fig.add_gridspec(2, 2)
    axes = [fig.add_subplot(layout[1, 0]), fig.add_subplot(layout[0, :]), fig.add_subplot(layout[1, 1])]
    for i in range(1, n_tasks + 1):
        v = per_run(history, arm, f"task{i}_total_reward")
        if v.size:
            x = np.arange(1, v.shape[1] + 1)
            goal = per_run(history, arm, f"task{i}_goal_y")
            name = f"task {i}, goal {goal_name(goal[0, 0])}" if goal.size else f"task {i}"
            axes[0].plot(x, v.mean(axis=0), color=TASK_COLORS[i - 1], label=f"{name}: mean")
            axes[0].fill_between(x, v.min(axis=0), v.max(axis=0), color=TASK_COLORS[i - 1], alpha=0.12, linewidth=0)
    axes[0].set_title("the single-goal tasks (the RVs' source)", fontsize=9)
    x = np.arange(1, n_ep + 1)
    axes[1].plot(x, reward.mean(axis=0), color="tab:blue", label="mean over runs")
    axes[1].fill_between(x, reward.min(axis=0), reward.max(axis=0), color="tab:green", alpha=0.3, linewidth=0,
                         label="min–max over runs")
    axes[1].axvline(OSCILLATION, color="grey", linestyle=":", linewidth=1, label=f"episode {OSCILLATION}")
    axes[1].set_title("alternating goals, from the transferred RVs (the text's figure)", fontsize=9)
    goals = np.unique(goal_y) if goal_y.size else np.zeros(0)
    for j, y in enumerate(goals):
        mask = goal_y[0] == y
        axes[2].plot(x[mask], reached[:, mask].mean(axis=0), marker=".", linewidth=0.8,
                     label=f"goal {goal_name(y)}: share of runs reaching it")
    axes[2].set_ylim(-0.05, 1.05)
    axes[2].set_title("alternating goals: runs reaching the episode's goal", fontsize=9)
    for ax, ylabel in zip(axes, ("total reward", "total reward", "share of runs")):
        ax.set_xlabel("episode")
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=7)
    in_turn = configured_goals(runs) or [(None, y) for y in goals]  # the order the goals come in
    fig.suptitle(f"fig-5.7: octopus arm, goal alternating {' / '.join(goal_name(y) for _, y in in_turn)} "
                 f"({runs.profile}, {n_runs} runs)",
                 fontsize=10)
    fig.tight_layout()
    data = history.pivot_table(index=["arm", "seed", "step"], columns="key", values="value").reset_index()

    w = min(WINDOW, n_ep)
    final = per_goal_share(reached, goal_y, slice(n_ep - w, n_ep))
    both = np.nanmin(final, axis=1) if final.size else np.zeros(n_runs)
    after = per_goal_share(reached, goal_y, slice(min(OSCILLATION, n_ep - 1), n_ep))
    transfer = Evidence(
        statistic=f"each run's smaller share, over the two goals, of its last {w} episodes with that goal that "
                  "reach it; mean over runs", samples=(both,), fn=lambda s: s.mean())
    labels = [goal_name(y) for y in goals]
    claims = [Claim(
        "C-5.7-transfer", "after about 20 episodes of oscillation the policy reaches both goals",
        f"last {w} episodes: {both.mean():.2f} reach the goal for the worse goal of each run ("
        + ", ".join(f"{lab} {final[:, j].mean():.2f}" for j, lab in enumerate(labels)) + "); after episode "
        f"{OSCILLATION}: " + ", ".join(f"{lab} {after[:, j].mean():.2f}" for j, lab in enumerate(labels)),
        evidence=transfer)]
    paper_notes = PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS, commits=PAPER_NOTES_COMMITS) if PAPER_NOTES else None
    notes = "\n\n".join(t for t in (task_notes(history, arm, n_tasks, goals, final, goal_name), goal_kernel_notes(runs))
                          if t)
    return Rendered(figure=fig, data=data, claims=claims, notes=notes, paper_notes=paper_notes)


def task_notes(history, arm: str, n_tasks: int, goals, final, goal_name) -> str:
    """The tasks' and the alternating run's last episodes (the last :data:`WINDOW`, or all of a
    shorter run: each part's own count is in its row), and each run's share per goal."""
    lines = ["## The source tasks and the transfer run", "",
             "| run part | runs | last episodes | their steps | share reaching the goal | RVs at the end |",
             "|---|---|---|---|---|---|"]
    for i in range(1, n_tasks + 1):
        steps = per_run(history, arm, f"task{i}_steps")
        if not steps.size:
            continue
        w = min(WINDOW, steps.shape[1])
        reach = per_run(history, arm, f"task{i}_reached_goal")[:, -w:].mean()
        n_rv = per_run(history, arm, f"task{i}_n_rv")
        rv = f"{n_rv[:, -1].mean():.1f}" if n_rv.size else "–"
        lines.append(f"| task {i} | {steps.shape[0]} | {w} | {steps[:, -w:].mean():.0f} | {reach:.2f} | {rv} |")
    steps = per_run(history, arm, "steps")
    n_rv = per_run(history, arm, "n_rv")
    w = min(WINDOW, steps.shape[1])
    reach = per_run(history, arm, "reached_goal")[:, -w:].mean()
    rv = f"{n_rv[:, -1].mean():.1f}" if n_rv.size else "–"
    lines.append(f"| alternating | {steps.shape[0]} | {w} | {steps[:, -w:].mean():.0f} | {reach:.2f} | {rv} |")
    if final.size:
        lines += ["", "Per goal, each run's share of its last episodes with that goal that reach it: "
                  + "; ".join(f"{goal_name(y)}: " + ", ".join(f"{v:.1f}" for v in final[:, j]) for j, y in enumerate(goals))]
    return "\n".join(lines)
