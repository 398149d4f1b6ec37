"""Multi-modal Q with RVM-RL: the relevance vectors at the modes of Q (Figure 5.2, §5.2.2).

Section 5.2.2 motivates RV sampling (eq. 5.2) with a figure of a small problem: "with multiple
RVs, depending on the selection of kernel parameters, it is likely to have more than one local
maximum … it is observed that the placements of relevance vectors are located at the modes of
the Q estimation surface". It shows (a) Q plots and (b) Q for all actions at "State 4", and
describes neither the problem nor any parameter. Ours:

- **The problem**: ``sbrl/ContinuousChain-v0`` with its defaults (:mod:`sbrl.envs.continuous_chain`):
  states 0..9, one real-valued jump a ∈ [−1, 1] that moves round(9a) states, the two ends goals
  (0.5 on the left, 1 on the right, terminal), −1 on every other step, a move past an end
  bouncing back off it. Every interior state reaches both ends in one jump, so its optimal
  Q*(s, ·) has two maxima, one per end, 1 apart in a (from state 4: a ≈ −0.44 to the left end,
  a ≈ 0.56 to the right), and −1 + γ elsewhere; :func:`sbrl.envs.continuous_chain.optimal_q`
  computes it exactly.
- **The agent**: chapter 5's, unchanged (:class:`sbrl.agents.replay_rvm.ReplayRVMAgent`, built
  by fig-5.5's :func:`experiments.fig_5_5.build_agent`): one RVM, relevant experience replay,
  RV sampling, c = 0.6, at most 100 iterations, tolerance 1e-5, no bias basis; γ_k = 10 (the
  chapter's one kernel width) on [s, a] standardised by the state bounds and the action box;
  γ = 0.99; ε 1 → 0.01 exponentially per episode; one fit per episode.

The job logs every episode's metrics (as fig-5.5), the final FA (``target.npz``) and
``q_grid.npz``: the learned Q and the exact Q* of every state on :data:`GRID` equally spaced
actions, with the RVs (state, action, weight). Its last step also logs the statistics below
(``rv_share_at_modes`` …) and the greedy (RV-sampling) policy's outcome from every interior
state.

C-5.2-rv-at-modes ("As learning converges, relevance vectors are placed at the modes of Q
function approximation") is decided by each run's share of its final RVs whose action lies
within :data:`DELTA` of a local maximum of the learned Q(s_rv, ·) at the RV's own state s_rv
(:func:`local_maxima` on the grid, maxima standing at least :data:`MIN_PROMINENCE` above their
surroundings), the mean over runs against the catalogue's threshold. Every RV counts once, with
its own state (one action stored at two states may sit at a mode at one and not the other; the
distinct RV actions of eq. 5.2 are counted beside it). Reported beside it: the same share and
the mean distance for the modes of the exact Q*, the share among positive-weight RVs, and the
number of local maxima of the learned Q(4, ·).
"""

from __future__ import annotations

import logging

import numpy as np
from omegaconf import DictConfig
from tqdm import tqdm

from experiments.fig_5_5 import build_agent

log = logging.getLogger(__name__)

CLAIMS = ("C-5.2-rv-at-modes",)
#: "(b) Q values for all actions at the State 4"
STATE = 4
#: actions of the grid on which Q and Q* are evaluated (step 2/800 = 0.0025 on [-1, 1])
GRID = 801
#: an RV action is "at" a mode within this distance in action units: 5% of the range [-1, 1],
#: less than one move of the chain (1/9), so the RV's jump is the mode's or its neighbour's
DELTA = 0.1
#: a local maximum of a learned Q(s, ·) counts when it stands at least this far above the
#: lowest point between it and any higher value (its prominence; 1% of the largest reward),
#: so that ripples of the kernel tails far from every RV are not modes
MIN_PROMINENCE = 0.01
#: the last episodes whose reward and steps the per-run notes average (the converged policy)
WINDOW = 50

#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = "the 10 paper runs (seeds 0-9, primary reading) of 2026-12-16"
PAPER_NOTES_COMMITS = ("3340046",)
PAPER_NOTES = """\
- **C-5.2-rv-at-modes fails on all RVs; the positive-weight RVs are at the modes.** 0.50 of
  the final RVs sit within 0.1 of a local maximum of the learned Q at their state (0.497
  [0.396, 0.629] against >= 0.8; one run, seed 3, 1.00). Of the 271 RVs of the 10 runs, 103
  have a positive weight, and 95% of those are at a mode of the learned Q (0.96 on average
  over runs) and 92% at a mode of the exact Q* (a jump that lands on an end): the bumps of the
  learned Q are its positive RVs, on Q*'s two ridges, as the text observes. The other 168 have a
  negative weight and only 14% of them are at a learned mode.
- **The negative RVs are the learned background.** Away from its two landing jumps Q* is
  -1 + γ = -0.01, but the learned Q at the negative RVs is -0.50 (median; quartiles -0.50,
  -0.49): y = -1 + γ max Q(s', ·) with the max over the RV actions (eq. 5.2, which the agent
  uses for the Bellman targets too) is -1 + 0.99 · 0.5 where the best RV action from s' is the
  jump to the left end (0.5) rather than the right (1). A model without a bias basis (fig-5.5's
  primary reading) spends negative-weight bases on that flat -0.5, half of them at jumps that
  bounce off a wall; about a quarter flank a positive RV within 0.25 at its state, sharpening
  its bump (the kernel, 0.69 between jumps one move apart, is wider than a landing jump's
  1/9).
- **Learning has converged, to RV sampling's own fixed point.** In the last 50 episodes 9 of
  10 runs take 1.0-1.14 steps per episode (seed 2: 2.7): the greedy jump lands on an end from
  93% of the interior states but is the optimal one (the right end) from 62%: an RV action
  that lands on the right end from a state must exist for eq. 5.2 to pick it, and late in a run
  (ε near 0.01) an exploratory jump that could add one is rare.
- **State 4 (panel b).** The learned Q(4, ·) has 2-5 local maxima (Q* has 2); in 8 of 10 runs
  one lies within 0.1 of each of Q*'s two modes (the jumps to the left and the right end),
  and 14 of the 16 extra ones are at the faces ±1 of the action box.
- **Runtime**: the sweep took 4 min on 2 busy cores (35 s of CPU for the 10 runs; MLflow's
  per-episode logging to the shared store is most of the wall time).
"""


# ----- modes ---------------------------------------------------------------------------
def local_maxima(values, grid, min_prominence: float = 0.0) -> np.ndarray:
    """The local maxima of ``values`` sampled at the increasing points ``grid``, as intervals
    (m, 2) [first, last grid point] (a single point for a strict maximum, the whole run for a
    plateau of equal values, so that a step function's modes are its top steps).

    A run of equal values is a local maximum when each neighbouring value is lower (at the
    ends of the grid there is one neighbour), and it counts when its prominence — its height
    above the higher of the lowest values on either side before a higher value (or the end of
    the grid) — exceeds ``min_prominence``. A constant has no maximum."""
    v = np.asarray(values, dtype=float).ravel()
    x = np.asarray(grid, dtype=float).ravel()
    if v.shape != x.shape:
        raise ValueError(f"values and grid must have the same length (got {v.shape} and {x.shape})")
    if v.size == 0 or np.isnan(v).any():
        return np.zeros((0, 2))
    change = np.flatnonzero(np.diff(v) != 0) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change - 1, [len(v) - 1]])
    h = v[starts]  # one value per run
    n = len(h)
    out = []
    for i in range(n):
        if (i > 0 and h[i - 1] >= h[i]) or (i < n - 1 and h[i + 1] >= h[i]):
            continue
        bases = []
        for side in (h[:i][::-1], h[i + 1:]):  # walk away from the run on each side
            if side.size == 0:
                continue
            higher = np.flatnonzero(side > h[i])
            stretch = side if higher.size == 0 else side[: higher[0]]
            bases.append(stretch.min())
        prominence = h[i] - max(bases) if bases else 0.0
        if prominence > min_prominence:
            out.append((x[starts[i]], x[ends[i]]))
    return np.array(out, dtype=float).reshape(-1, 2)


def distance_to_modes(action: float, modes: np.ndarray) -> float:
    """The distance from ``action`` to the nearest mode interval (0 inside one); inf if none."""
    modes = np.asarray(modes, dtype=float).reshape(-1, 2)
    if len(modes) == 0:
        return float("inf")
    return float(np.min(np.maximum(np.maximum(modes[:, 0] - action, action - modes[:, 1]), 0.0)))


def q_on_grid(model, states, grid) -> np.ndarray:
    """Q(s, a) of ``model`` (an FA over [s, a] rows) for every state and grid action, (S, G)."""
    states = np.asarray(states, dtype=float).ravel()
    grid = np.asarray(grid, dtype=float).ravel()
    X = np.column_stack([np.repeat(states, len(grid)), np.tile(grid, len(states))])
    return np.asarray(model.predict(X), dtype=float).reshape(len(states), len(grid))


def rv_table(grid, states, q_learned, q_true, rv, weights, delta: float = DELTA,
             min_prominence: float = MIN_PROMINENCE) -> dict:
    """Per RV (rows of ``rv``: [s, a]): its state, action, weight, the distance of its action to
    the nearest local maximum of the learned Q(s, ·) and of the exact Q*(s, ·) at its own state,
    and whether each is within ``delta``. ``q_learned``/``q_true`` are (S, G) over ``states``."""
    states = np.asarray(states, dtype=float).ravel()
    rv = np.asarray(rv, dtype=float).reshape(-1, 2)
    learned_modes = {}
    true_modes = {}
    d_learned, d_true = np.empty(len(rv)), np.empty(len(rv))
    for i, (s, a) in enumerate(rv):
        row = int(np.flatnonzero(states == s)[0])
        if row not in learned_modes:
            learned_modes[row] = local_maxima(q_learned[row], grid, min_prominence)
            true_modes[row] = local_maxima(q_true[row], grid, 0.0)
        d_learned[i] = distance_to_modes(a, learned_modes[row])
        d_true[i] = distance_to_modes(a, true_modes[row])
    return {"state": rv[:, 0], "action": rv[:, 1], "weight": np.asarray(weights, dtype=float).ravel(),
            "distance_learned": d_learned, "distance_true": d_true,
            "at_learned_mode": d_learned <= delta, "at_true_mode": d_true <= delta}


def run_statistics(grid, states, q_learned, q_true, rv, weights) -> dict:
    """One run's numbers (logged on the job's last step, recomputed by the report): the shares
    of RVs at a learned / true mode (0 for a run without RVs), the share among positive-weight
    RVs, the mean distance to the true modes, the RV counts and the learned Q(4, ·)'s maxima."""
    t = rv_table(grid, states, q_learned, q_true, rv, weights)
    n = len(t["state"])
    positive = t["weight"] > 0
    row = int(np.flatnonzero(np.asarray(states, dtype=float) == STATE)[0])
    return {
        "rv_share_at_modes": float(t["at_learned_mode"].mean()) if n else 0.0,
        "rv_share_at_true_modes": float(t["at_true_mode"].mean()) if n else 0.0,
        "rv_share_at_modes_positive": float(t["at_learned_mode"][positive].mean()) if positive.any() else 0.0,
        "rv_mean_distance_true": float(t["distance_true"].mean()) if n else float("nan"),
        "n_rv_final": float(n), "n_rv_positive": float(positive.sum()),
        "n_rv_actions_final": float(len(np.unique(t["action"]))),
        "n_modes_state4": float(len(local_maxima(q_learned[row], grid, MIN_PROMINENCE))),
    }


# ----- the job -------------------------------------------------------------------------
def greedy_outcome(env, model, gamma: float) -> dict:
    """The greedy policy of ``model`` (RV sampling, eq. 5.2, no exploration) from every interior
    state: the share of states whose greedy jump is optimal (its Q* is max Q*(s, ·)) and the
    share whose jump lands on a goal (either end)."""
    from sbrl.action_search import ActionBox, RVSampling
    from sbrl.envs.continuous_chain import move_of, optimal_q, optimal_values

    base = env.unwrapped
    interior = np.arange(1, base.n_states - 1)
    search = RVSampling(ActionBox.from_space(base.action_space))
    actions = np.array([search.select(model, [float(s)], np.random.default_rng(0))[0] for s in interior])
    q_taken = optimal_q(base, gamma, actions)[interior, np.arange(len(interior))]
    best = optimal_values(base, gamma)[interior]
    lands = [base.is_terminal(base.next_state(int(s), int(m))) for s, m in zip(interior, move_of(actions, base.max_move))]
    return {"greedy_optimal_share": float(np.mean(np.isclose(q_taken, best))),
            "greedy_goal_share": float(np.mean(lands))}


def run(cfg: DictConfig, run) -> None:
    """Learn for ``agent.n_episodes`` episodes, logging each; then log the final FA
    (``target.npz``), the learned Q and the exact Q* on the action grid with the RVs
    (``q_grid.npz``), and the run's statistics on the last step."""
    from sbrl.agents.replay_rvm import run_episodes
    from sbrl.envs.continuous_chain import optimal_q

    agent = build_agent(cfg)
    n = int(cfg.agent.n_episodes)
    with tqdm(total=n, desc=f"{cfg.figure} {cfg.arm} seed={cfg.seed}", leave=False, disable=None) as bar:
        history = run_episodes(agent, n, run.log_metrics, progress=bar)
    model = agent.q
    run.log_model("target", model)
    base = agent.env
    low, high = base.action_space.low[0], base.action_space.high[0]
    grid = np.linspace(low, high, GRID)
    states = np.arange(base.n_states, dtype=float)
    q_learned = q_on_grid(model, states, grid)
    q_true = optimal_q(base, float(cfg.agent.discount), grid)
    rv = np.asarray(model.relevance_vectors_, dtype=float).reshape(-1, 2)
    run.log_npz("q_grid", actions=grid, states=states, q_learned=q_learned, q_true=q_true, rv=rv,
                rv_weight=np.asarray(model.coef_, dtype=float), discount=np.array(float(cfg.agent.discount)))
    stats = run_statistics(grid, states, q_learned, q_true, rv, model.coef_)
    stats.update(greedy_outcome(base, model, float(cfg.agent.discount)))
    run.log_metrics(n, stats)
    log.info("%s seed=%d: %d RVs, %.2f at a mode of the learned Q, last %d episodes %.2f reward", cfg.arm, cfg.seed,
             int(stats["n_rv_final"]), stats["rv_share_at_modes"], min(WINDOW, n),
             np.mean([h["total_reward"] for h in history[-WINDOW:]]))


def _load(runs) -> list:
    """Per run (by seed): its seed, run id and ``q_grid.npz`` arrays, with its statistics and
    RV table recomputed from them."""
    out = []
    for row in runs.frame.sort_values("seed").itertuples(index=False):
        g = runs.npz(row.run_id, "q_grid")
        item = {"seed": int(row.seed), "run_id": row.run_id, **g}
        item["stats"] = run_statistics(g["actions"], g["states"], g["q_learned"], g["q_true"], g["rv"],
                                       g["rv_weight"])
        item["table"] = rv_table(g["actions"], g["states"], g["q_learned"], g["q_true"], g["rv"], g["rv_weight"])
        out.append(item)
    return out


def _draw_heat(ax, q, grid, states, title, vmin, vmax, rv=None, weights=None):
    """Q over interior states × actions as an image, the RVs on it (filled: positive weight,
    crosses: negative)."""
    interior = slice(1, len(states) - 1)
    image = ax.imshow(q[interior], aspect="auto", origin="lower", cmap="viridis", vmin=vmin, vmax=vmax,
                      extent=(grid[0], grid[-1], states[1] - 0.5, states[-2] + 0.5), interpolation="nearest")
    if rv is not None and len(rv):
        pos = weights > 0
        ax.scatter(rv[pos, 1], rv[pos, 0], s=28, facecolor="white", edgecolor="black", linewidth=0.8, zorder=3,
                   label="RV, weight > 0")
        ax.scatter(rv[~pos, 1], rv[~pos, 0], s=24, marker="x", color="red", linewidth=1.1, zorder=3,
                   label="RV, weight < 0")
    ax.set_xlabel("action a (the jump moves round(9a) states)")
    ax.set_ylabel("state s")
    ax.set_yticks(states[interior])
    ax.set_title(title, fontsize=9)
    return image


def chain_text(runs) -> str:
    """The runs' chain in words, from the env the runs configured (sbrl.envs.continuous_chain):
    its states, the jump, the goals' rewards and the step reward."""
    import yaml

    from sbrl.envs.continuous_chain import ContinuousChainEnv

    prefix = "params.env.kwargs."
    kwargs = {c[len(prefix):]: yaml.safe_load(str(runs.frame[c].iloc[0])) for c in runs.frame.columns
              if c.startswith(prefix) and runs.frame[c].notna().any()}
    env = ContinuousChainEnv(**kwargs)
    (first,), (last,) = env.state_bounds
    low, high = float(env.action_space.low[0]), float(env.action_space.high[0])
    return (f"states {first:g}–{last:g}, jump a ∈ [{low:g}, {high:g}] moving round({env.max_move}a) states, goals "
            f"{env.left_reward:g} at the left end and {env.right_reward:g} at the right, {env.step_reward:g} per "
            "other step")


def report(runs):
    import matplotlib.pyplot as plt
    import pandas as pd

    from sbrl.report import Claim, Evidence, PaperNotes, Rendered

    items = _load(runs)
    first = items[0]
    grid, states = first["actions"], first["states"]
    row4 = int(np.flatnonzero(states == STATE)[0])

    # ----- the figure: (a) the first run's learned Q with its RVs, the exact Q*; (b) Q(4, ·)
    fig = plt.figure(figsize=(15, 8.6), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=[1.0, 0.9])
    ax_l, ax_t = top.subplots(1, 2, sharey=True)
    interior = first["q_true"][1:-1]
    vmin = float(min(np.nanmin(interior), np.nanmin(first["q_learned"][1:-1])))
    vmax = float(max(np.nanmax(interior), np.nanmax(first["q_learned"][1:-1])))
    t = first["table"]
    image = _draw_heat(ax_l, first["q_learned"], grid, states,
                       f"(a) learned Q(s, a), seed {first['seed']}: {len(t['state'])} RVs, "
                       f"{t['at_learned_mode'].mean() if len(t['state']) else 0:.2f} of them within {DELTA:g} "
                       "of a local maximum of Q(s, ·)", vmin, vmax, first["rv"], first["rv_weight"])
    _draw_heat(ax_t, first["q_true"], grid, states, "the exact optimal Q*(s, a) (value iteration), the same RVs",
               vmin, vmax, first["rv"], first["rv_weight"])
    ax_l.legend(fontsize=7, loc="upper right", framealpha=0.8)
    top.colorbar(image, ax=[ax_l, ax_t], shrink=0.9, label="Q")
    ax = bottom.subplots()
    for item in items[1:]:
        ax.plot(grid, item["q_learned"][row4], color="tab:blue", alpha=0.25, linewidth=0.8)
    if len(items) > 1:
        ax.plot([], [], color="tab:blue", alpha=0.25, linewidth=0.8, label="learned Q(4, a), the other runs")
    ax.plot(grid, first["q_learned"][row4], color="tab:blue", linewidth=2.0,
            label=f"learned Q(4, a), seed {first['seed']}")
    ax.plot(grid, first["q_true"][row4], color="black", linestyle="--", linewidth=1.2, label="exact Q*(4, a)")
    at4 = first["rv"][:, 0] == STATE if len(first["rv"]) else np.zeros(0, bool)
    if at4.any():
        a4 = first["rv"][at4, 1]
        q4 = np.interp(a4, grid, first["q_learned"][row4])
        pos = first["rv_weight"][at4] > 0
        ax.scatter(a4[pos], q4[pos], s=60, facecolor="white", edgecolor="black", zorder=4,
                   label=f"RVs at state 4 (seed {first['seed']}), weight > 0")
        ax.scatter(a4[~pos], q4[~pos], s=50, marker="x", color="red", zorder=4, label="RVs at state 4, weight < 0")
    others = np.unique(first["rv"][~at4, 1]) if len(first["rv"]) else np.zeros(0)
    if len(others):  # RV sampling's other candidates at state 4 (eq. 5.2: the actions of every RV)
        ax.scatter(others, np.interp(others, grid, first["q_learned"][row4]), s=14, marker="|", color="tab:purple",
                   zorder=3, label="the other RVs' actions (eq. 5.2's candidates) at state 4")
    modes = local_maxima(first["q_learned"][row4], grid, MIN_PROMINENCE)
    if len(modes):
        centre = modes.mean(axis=1)
        ax.scatter(centre, np.interp(centre, grid, first["q_learned"][row4]), s=40, marker="v", color="tab:orange",
                   zorder=5, label="local maxima of the learned Q(4, ·)")
    ax.set_xlabel("action a")
    ax.set_ylabel("Q(4, a)")
    ax.set_title(f"(b) Q values for all actions at state {STATE} ({len(items)} runs)", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    fig.suptitle(f"fig-5.2: multi-modal Q of RVM-RL (one RVM, RV sampling) on the 10-state chain with a continuous "
                 f"jump ({runs.profile}, {len(items)} runs)", fontsize=10)

    # ----- the data: every RV of every run, and the state-4 curves (every 4th grid point)
    rv_rows = [pd.DataFrame({"kind": "rv", "seed": it["seed"], "state": it["table"]["state"],
                             "action": it["table"]["action"], "weight": it["table"]["weight"],
                             "distance_learned_mode": it["table"]["distance_learned"],
                             "distance_true_mode": it["table"]["distance_true"]}) for it in items]
    curve_rows = [pd.DataFrame({"kind": "q_state4", "seed": it["seed"], "state": float(STATE),
                                "action": it["actions"][::4], "value": it["q_learned"][row4][::4]}) for it in items]
    curve_rows.append(pd.DataFrame({"kind": "q_star_state4", "seed": np.nan, "state": float(STATE),
                                    "action": grid[::4], "value": first["q_true"][row4][::4]}))
    data = pd.concat(rv_rows + curve_rows, ignore_index=True)

    # ----- the claim
    stats = pd.DataFrame([dict(seed=it["seed"], **it["stats"]) for it in items])
    share = stats["rv_share_at_modes"].to_numpy(float)
    evidence = Evidence(
        statistic=f"each run's share of its final RVs whose action is within {DELTA:g} of a local maximum of the "
                  f"learned Q(s, ·) at the RV's state (prominence > {MIN_PROMINENCE:g}); mean over runs",
        samples=(share,), fn=lambda x: x.mean())
    true_share = stats["rv_share_at_true_modes"].to_numpy(float)
    positive = stats["rv_share_at_modes_positive"].to_numpy(float)
    claim = Claim(
        "C-5.2-rv-at-modes", "\"relevance vectors are placed at the modes of Q function approximation\"",
        f"{share.mean():.2f} of the RVs sit at a local maximum of the learned Q (runs: "
        f"{', '.join(f'{x:.2f}' for x in share)}); among positive-weight RVs {positive.mean():.2f}",
        evidence=evidence,
        note=(f"at a maximum of the exact Q* (within {DELTA:g}): {true_share.mean():.2f} of the RVs, mean distance "
              f"{np.nanmean(stats['rv_mean_distance_true']):.3f}; local maxima of the learned Q(4, ·) per run: "
              f"{', '.join(str(int(x)) for x in stats['n_modes_state4'])} (Q* has 2)"))
    paper_notes = (PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS, commits=PAPER_NOTES_COMMITS)
                   if PAPER_NOTES.strip() else None)
    return Rendered(figure=fig, data=data, claims=[claim], notes=run_notes(runs, stats), paper_notes=paper_notes)


def run_notes(runs, stats) -> str:
    """The per-run table of the README, with the protocol."""
    history = runs.metric_history(["total_reward", "steps"])
    last = {}
    for seed, frame in history.groupby("seed"):
        for key in ("total_reward", "steps"):
            v = frame[frame.key == key].sort_values("step")["value"].to_numpy()
            last[(seed, key)] = v[-WINDOW:].mean() if len(v) else float("nan")
    n_ep = runs.param("agent.n_episodes")
    lines = [
        "## Protocol", "",
        f"Each run learns for {n_ep} episodes on `sbrl/ContinuousChain-v0` ({chain_text(runs)}). Its final RVM is "
        f"evaluated on {GRID} actions at every state. A local maximum of the learned Q(s, ·) is a grid point (or "
        f"a run of equal values) above both neighbours with a prominence above {MIN_PROMINENCE:g}; an RV is at a "
        f"mode when its action is within {DELTA:g} of one at the RV's own state. The exact Q* is a step function "
        "in a (one value per move): its maxima are the moves that land on either end.", "",
        "## Per run", "",
        f"| seed | RVs (positive weight) | distinct RV actions | at a learned mode | at a mode of Q* | mean distance to "
        f"a mode of Q* | maxima of Q({STATE}, ·) | greedy jump optimal / lands | last {WINDOW} episodes: reward, steps |",
        "|---|---|---|---|---|---|---|---|---|"]
    frame = runs.frame.set_index("seed")
    for r in stats.itertuples(index=False):
        opt = frame.loc[r.seed].get("metrics.greedy_optimal_share", np.nan)
        goal = frame.loc[r.seed].get("metrics.greedy_goal_share", np.nan)
        lines.append(f"| {r.seed} | {int(r.n_rv_final)} ({int(r.n_rv_positive)}) | {int(r.n_rv_actions_final)} | "
                     f"{r.rv_share_at_modes:.2f} | {r.rv_share_at_true_modes:.2f} | {r.rv_mean_distance_true:.3f} | "
                     f"{int(r.n_modes_state4)} | {opt:.2f} / {goal:.2f} | "
                     f"{last.get((r.seed, 'total_reward'), np.nan):.2f}, {last.get((r.seed, 'steps'), np.nan):.2f} |")
    return "\n".join(lines)
