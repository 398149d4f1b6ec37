"""What the chapter-3 RL figures share (fig-3.2, fig-3.3, fig-3.4): the online agent of an
arm (Algorithm 1, or the GPTD baseline), the per-episode job, the greedy evaluation, and the
statistics their reports check the claims with.

The job of one arm and seed runs ``agent.n_episodes`` episodes of ``agent.steps_per_episode``
steps. After every episode it logs (step = episode number, 1-based):

- ``reward``: mean reward per step of the learning episode (exploration on) — the curves of
  Figures 3.2–3.4;
- ``n_rv``: number of bases of the FA at the end of the episode (RVs of the (bo)RVM, RVs of
  all moRVM outputs, or the GPTD dictionary);
- ``exploration``: ε or τ used in the episode;
- every ``eval_every`` episodes, ``greedy_reward``: mean reward per step of the greedy policy
  of the current Q. For the finite tasks (two-state, chain) this is exact: the greedy policy
  is walked through the env's transition table from *every* state, and ``optimal_fraction``
  is the fraction of start states from which it earns the optimal return. For the marble it
  is simulated from ``evaluation.n_start_states`` fixed start states.

At step 0 it logs the reference the claims compare with: ``optimal_reward`` (finite tasks:
dynamic programming over the transition table, the best mean reward per step from a uniform
start, the env's own start distribution) or ``reference_reward`` (marble: the best
switching-line controller a = −sign(x + c v), a near-optimal hand-made policy, over the same
start states).
"""

from __future__ import annotations

import logging
import time
from typing import Callable, Dict, Optional

import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig
from tqdm import tqdm

from sbrl.agents.common import StateActionInputs, fixed_start_states, greedy_evaluation, make_env
from sbrl.agents.online_sarsa import OnlineSARSAAgent, count_bases
from sbrl.seeding import child_seed, rng

log = logging.getLogger(__name__)


# --------------------------------------------------------------------------------------
# Building the agent of an arm
# --------------------------------------------------------------------------------------
def build_agent(cfg: DictConfig):
    """The arm's agent: :class:`OnlineSARSAAgent` (``agent.kind: online_sarsa``) with the arm's
    online RVM, or the online GPTD agent (``agent.kind: gptd``) behind the same interface."""
    env = make_env(cfg.env)
    exploration = instantiate(cfg.exploration)
    a = cfg.agent
    try:
        if a.kind == "gptd":
            from sbrl.agents.gptd import GPTDAgent

            overrides = {} if cfg.fa.get("bounds") is not None else {"bounds": StateActionInputs(env).bounds_list()}
            gptd = instantiate(cfg.fa, **overrides)
            return GPTDEpisodes(GPTDAgent(cfg.env, gptd, exploration, rng(cfg.seed, "exploration"),
                                          child_seed(cfg.seed, "env")))
        per_action = "n_outputs" in cfg.fa
        layout = "per_action" if per_action else "state_action"
        overrides = {}
        if cfg.fa.get("bounds") is None:
            overrides["bounds"] = OnlineSARSAAgent.input_bounds(env, layout)
        if per_action and cfg.fa.get("n_outputs") is None:
            overrides["n_outputs"] = int(env.action_space.n)  # eq. 3.1: one output per action
        fa = instantiate(cfg.fa, **overrides)
        return OnlineSARSAAgent(cfg.env, fa, exploration, rng(cfg.seed, "exploration"), child_seed(cfg.seed, "env"),
                                discount=a.discount, rule=a.rule, refresh_targets=a.refresh_targets, layout=layout)
    finally:
        env.close()


class GPTDEpisodes:
    """The online GPTD agent (GPSARSA) run episode by episode like :class:`OnlineSARSAAgent`:
    one ``collect(n_steps)`` from a fresh reset per episode, then one decay of exploration."""

    def __init__(self, agent):
        self.agent = agent
        self.env = agent.env
        self.n_actions = agent.n_actions
        self.samples = 0
        self.time_fit = 0.0

    def q_values(self, states: np.ndarray) -> np.ndarray:
        return self.agent.q_values(states)

    def run_episode(self, n_steps: int) -> Dict[str, float]:
        before = self.agent.timers.fit
        m = self.agent.collect(n_steps)
        self.agent.exploration.advance()
        self.samples += n_steps
        t_fit = self.agent.timers.fit - before
        self.time_fit += t_fit
        return {"reward": m["collected_reward"], "return": m["collected_reward"] * n_steps, "n_rv": m["n_rv"],
                "exploration": m["epsilon"], "time_fit": t_fit}

    @property
    def model(self):
        return self.agent.gptd


# --------------------------------------------------------------------------------------
# Greedy evaluation
# --------------------------------------------------------------------------------------
class TabularEvaluation:
    """Exact evaluation on a finite deterministic env with ``transition_table()`` (two-state,
    chain): every state is a start state (observation = state index), episodes of ``horizon``
    steps, as the learning episodes."""

    def __init__(self, env, horizon: int):
        self.next, self.reward = (np.asarray(t) for t in env.unwrapped.transition_table())
        self.n_states = self.next.shape[0]
        self.horizon = int(horizon)
        self.states = np.arange(self.n_states, dtype=float)[:, None]
        # finite-horizon dynamic programming: V_h(s) = max_a [R(s, a) + V_{h-1}(s'(s, a))]
        V = np.zeros(self.n_states)
        for _ in range(self.horizon):
            V = (self.reward + V[self.next]).max(axis=1)
        self.optimal_returns = V

    @property
    def optimal_reward(self) -> float:
        """Best mean reward per step from a uniformly drawn start state."""
        return float(self.optimal_returns.mean() / self.horizon)

    def policy_returns(self, policy: np.ndarray) -> np.ndarray:
        """H-step return of a deterministic policy (action index per state) from every state."""
        k = np.arange(self.n_states)
        total = np.zeros(self.n_states)
        for _ in range(self.horizon):
            a = policy[k]
            total += self.reward[k, a]
            k = self.next[k, a]
        return total

    def __call__(self, q_values: Callable[[np.ndarray], np.ndarray]) -> Dict[str, float]:
        policy = np.asarray(q_values(self.states)).argmax(axis=1)  # ties: the first action
        returns = self.policy_returns(policy)
        return {"greedy_reward": float(returns.mean() / self.horizon),
                "optimal_fraction": float(np.mean(returns >= self.optimal_returns - 1e-9))}


class SimulatedEvaluation:
    """Greedy episodes from fixed start states (the marble): ``evaluation`` config group."""

    def __init__(self, env_cfg, ev_cfg, horizon: int):
        self.env_cfg = env_cfg
        self.horizon = int(horizon)
        self.starts = fixed_start_states(env_cfg, int(ev_cfg.n_start_states), seed=int(ev_cfg.start_seed))

    def __call__(self, q_values) -> Dict[str, float]:
        result = greedy_evaluation(self.env_cfg, q_values, self.starts, self.horizon)
        return {"greedy_reward": float(np.mean(result["mean_reward"]))}

    def reference_reward(self) -> Optional[float]:
        """Mean reward per step of the best switching-line controller a = −sign(x + c·v),
        c on a grid (push toward the goal, brake early enough): a near-optimal reference for
        the marble. None for other continuous envs."""
        env = make_env(self.env_cfg).unwrapped
        name = type(env).__name__
        env.close()
        if name != "MarbleEnv":
            return None
        best = 0.0
        for c in SWITCH_GAINS:
            def q(states, c=c):
                s = np.atleast_2d(states)
                push = np.where(s[:, 0] + c * s[:, 1] > 0, 0, 2)  # index 0: a = -1, 2: a = +1
                return np.eye(3)[push]
            best = max(best, float(np.mean(greedy_evaluation(self.env_cfg, q, self.starts, self.horizon)["mean_reward"])))
        return best


def make_evaluation(cfg: DictConfig, env):
    horizon = int(cfg.agent.steps_per_episode)
    if hasattr(env.unwrapped, "transition_table"):
        return TabularEvaluation(env, horizon)
    return SimulatedEvaluation(cfg.env, cfg.evaluation, horizon)


# --------------------------------------------------------------------------------------
# The job
# --------------------------------------------------------------------------------------
def run_online_job(cfg: DictConfig, run) -> None:
    """Train the arm online for ``agent.n_episodes`` episodes, logging per episode (see the
    module docstring), then the final FA (``model.npz``) and the final greedy Q
    (``final.npz``)."""
    a = cfg.agent
    n_episodes, n_steps, every = int(a.n_episodes), int(a.steps_per_episode), int(a.eval_every)
    agent = build_agent(cfg)
    evaluate = make_evaluation(cfg, agent.env)
    first: Dict[str, float] = {"n_rv": 0.0}
    if isinstance(evaluate, TabularEvaluation):
        first["optimal_reward"] = evaluate.optimal_reward
    else:
        ref = evaluate.reference_reward()
        if ref is not None:
            first["reference_reward"] = ref
    if every:
        first.update(evaluate(agent.q_values))
    run.log_metrics(0, first)
    t_start = time.perf_counter()
    for e in tqdm(range(1, n_episodes + 1), desc=f"{cfg.figure} {cfg.arm} seed={cfg.seed}", leave=False, disable=None):
        m = agent.run_episode(n_steps)
        metrics = {"reward": m["reward"], "n_rv": m["n_rv"], "exploration": m["exploration"]}
        if "unconverged_fits" in m:  # the episode's per-sample fits that max_iter stopped
            metrics["unconverged_fits"] = m["unconverged_fits"]
        if every and (e % every == 0 or e == n_episodes):
            metrics.update(evaluate(agent.q_values))
        run.log_metrics(e, metrics)
        if e % max(1, n_episodes // 10) == 0:
            log.info("episode %d/%d: reward %.3f, %d bases, exploration %.3f", e, n_episodes, m["reward"],
                     m["n_rv"], m["exploration"])
    wall = time.perf_counter() - t_start
    # the episode in which TD diverged and learning stopped (0: it never did; OnlineSARSAAgent)
    at = getattr(agent, "diverged_at", None)  # (the GPTD agent has no such guard)
    diverged = 0 if at is None else 1 + at // n_steps
    run.log_metrics(n_episodes, {"time_total": wall, "time_fit": agent.time_fit,
                                 "ms_per_update": 1e3 * agent.time_fit / max(1, agent.samples),
                                 "diverged_episode": float(diverged)})
    run.log_model("model", agent.model)
    final = {}
    if isinstance(evaluate, TabularEvaluation):
        final["states"] = evaluate.states
        final["q"] = agent.q_values(evaluate.states)
        final["optimal_returns"] = evaluate.optimal_returns
    else:
        final["start_states"] = evaluate.starts
        final["q_starts"] = agent.q_values(evaluate.starts)
    rvs = relevance_vector_sets(agent.model)
    for k, r in enumerate(rvs):
        final[f"rv_{k}"] = np.asarray(r, dtype=float)
    run.log_npz("final", **final)


def relevance_vector_sets(model) -> list:
    """The basis inputs of the final FA, one array per output (GPTD: its dictionary)."""
    if hasattr(model, "dictionary_"):
        return [np.asarray(model.dictionary_)]
    if count_bases(model) == 0:
        return []
    rvs = model.relevance_vectors_
    return list(rvs) if isinstance(rvs, (list, tuple)) else [rvs]


# --------------------------------------------------------------------------------------
# Report statistics
# --------------------------------------------------------------------------------------
def late_window(n_episodes: int) -> int:
    """Episodes averaged for "at the end": the last 50, or the last fifth of a short run."""
    return max(1, min(50, n_episodes // 5))


def late_stats(values: np.ndarray, window: int) -> Dict[str, float]:
    """For runs × episodes values: mean over runs of the last-``window`` mean (``mean``), the
    std across runs of that per-run mean (``across``), and the mean within-run std over the
    window (``within``, oscillation)."""
    tail = np.asarray(values, dtype=float)[:, -window:]
    per_run = tail.mean(axis=1)
    return {"mean": float(per_run.mean()), "across": float(per_run.std()), "within": float(tail.std(axis=1).mean()),
            "min_run": float(per_run.min()), "runs": int(values.shape[0])}


def logged_constant(history, key: str) -> Optional[float]:
    """The value of a metric logged once (step 0), e.g. ``optimal_reward``; None if absent."""
    rows = history[history["key"] == key]
    return None if rows.empty else float(rows["value"].mean())


#: the gains c of the reference controller a = −sign(x + c·v) tried on the marble (the best is kept)
SWITCH_GAINS = np.linspace(0.0, 6.0, 25)
#: the rewards of the chain (fig-3.3) and the marble (fig-3.4): every step earns between these
REWARD_RANGE = (0.0, 1.0)


def final_q_range(runs, key: str) -> Dict[str, Dict[str, float]]:
    """Per arm, how far the final Q (array ``key`` of each run's ``final.npz``: ``q`` on every
    chain state, ``q_starts`` at the marble's start states) leaves the range any policy's
    values can take, :data:`REWARD_RANGE` / (1 − discount) (the chain's, the marble's
    rewards): ``max_abs`` the median over runs of max |Q|, ``outside`` the share of runs
    with a Q more than 1% of the bound outside it, ``bound``, and ``rv`` the
    :func:`final_rv_geometry` of the arm. A diverged TD fit shows here, where the greedy
    reward alone cannot say why a run fails."""
    out: Dict[str, Dict[str, float]] = {}
    history = runs.metric_history(["diverged_episode"])  # absent from runs made before the guard
    for arm in runs.arms:
        frame = runs.of_arm(arm)
        episodes = history[(history.arm == arm) & (history.value > 0)].value
        discount = float(frame["params.agent.discount"].iloc[0])
        low, bound = (r / (1.0 - discount) for r in REWARD_RANGE)
        lo, hi = [], []
        for run_id in frame["run_id"]:
            q = np.asarray(runs.npz(run_id, "final")[key], dtype=float)
            lo.append(q.min())
            hi.append(q.max())
        lo, hi = np.array(lo), np.array(hi)
        outside = (lo < -0.01 * bound) | (hi > 1.01 * bound)
        out[arm] = {"low": low, "bound": bound, "max_abs": float(np.median(np.maximum(np.abs(lo), np.abs(hi)))),
                    "outside": float(outside.mean()), "runs": int(len(lo)), "rv": final_rv_geometry(runs, arm),
                    "diverged": sorted(int(e) for e in episodes)}
    return out


def final_rv_geometry(runs, arm: str) -> Optional[Dict[str, float]]:
    """For an online-RVM arm, the final model's (``model.npz``) largest kernel value between two
    RVs of one output and largest |weight|, each the median over runs (of the max over
    outputs); None for other FAs (GPTD). Nearly collinear RVs (k → 1) carrying huge weights
    are how a diverged fit looks from inside."""
    from sbrl import tracking

    k_max, w_max = [], []
    for run_id in runs.of_arm(arm)["run_id"]:
        model = tracking.download_model(run_id, "model")
        outputs = getattr(model, "estimators_", [model])
        if not all(hasattr(est, "stored_X_") for est in outputs):
            return None
        k_run, w_run = 0.0, 0.0
        for est in outputs:
            if not hasattr(est, "coef_") or len(est.coef_) == 0:
                continue
            w_run = max(w_run, float(np.abs(est.coef_).max()))
            if len(est.coef_) > 1:
                K = est.kernel_(est.relevance_vectors_, est.relevance_vectors_)
                np.fill_diagonal(K, 0.0)
                k_run = max(k_run, float(K.max()))
        k_max.append(k_run)
        w_max.append(w_run)
    return {"k_rv": float(np.median(k_max)), "w_max": float(np.median(w_max))} if k_max else None


def q_range_rows(qr: Dict[str, Dict[str, float]], label) -> list:
    """Markdown table rows of :func:`final_q_range` and, where present (key ``rv``), of
    :func:`final_rv_geometry` (``label(arm)`` names an arm)."""
    rows = ["| arm | feasible range | median over runs of max abs(final Q) | runs with Q outside it "
            "| max k(RV, RV) of an output | max abs(weight) | runs whose TD diverged (episode learning stopped) |",
            "|---|---|---|---|---|---|---|"]
    for arm, r in qr.items():
        g = r.get("rv")
        d = r.get("diverged", [])
        rows.append(f"| {label(arm)} | [{r.get('low', 0.0):.0f}, {r['bound']:.0f}] | {r['max_abs']:.3g} | "
                    f"{r['outside']:.0%} of {r['runs']} | "
                    + (f"{g['k_rv']:.3f} | {g['w_max']:.3g} |" if g else "– | – |")
                    + (f" {len(d)} ({', '.join(map(str, d))}) |" if d else f" {len(d)} |"))
    return rows


def plot_mean_std(ax, steps, values, label: str, color=None) -> None:
    """Mean over runs with a ±1 std band (the dissertation's Fig. 3.4 shades the variance)."""
    values = np.asarray(values, dtype=float)
    mean, std = values.mean(axis=0), values.std(axis=0)
    (line,) = ax.plot(steps, mean, label=label, color=color, linewidth=1.2)
    ax.fill_between(steps, mean - std, mean + std, color=line.get_color(), alpha=0.2, linewidth=0)


def tidy_data(history):
    """The plotted data as one row per (arm, seed, episode)."""
    return history.pivot_table(index=["arm", "seed", "step"], columns="key", values="value").reset_index()
