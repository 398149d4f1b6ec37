"""Actor-critic reinforcement learning with two accurate online SVRs (SVR-RL, Table 4.1).

The dissertation (section 4.2) drops its value-based online-SVR baseline (oSVR-RL, Lee et al.
2009, ref. [61]) because of its support-vector growth, and counts support vectors instead
with "the actor-critic SVR-RL [62]" (D.-H. Lee, J.-J. Kim & J.-J. Lee, "Online support
vector regression based actor-critic method", IECON 2010), which "generates fewer SVs than
oSVR-RL"; Table 4.1 sets its SV counts beside RVM-RL's RV counts on mountain car.

The text of ref. [62] was not available to us; the agent below is our reading of "an
actor-critic whose critic and actor are accurate online SVRs" (Ma, Theiler & Perkins 2003,
ref. [75]; :class:`sbrl.fa.svr.OnlineSVR`) for discrete actions: the classic actor-critic
of Barto, Sutton & Anderson (1983) in the form of Sutton & Barto (1998, section 6.6), with
each of its two tables replaced by an online SVR that receives one new training sample per
step.

Per step t, in state s_t (Sutton & Barto 1998, section 6.6):

1. **act** with the actor's Gibbs (softmax) policy over its action preferences,
   π(a | s_t) ∝ exp(p(s_t, a) / τ)  (τ from the ``exploration`` group, decayed per minibatch);
2. observe r_t and s_{t+1}; the **TD error** of the critic V is
   δ_t = r_t + γ V(s_{t+1}) − V(s_t),   with V(s_{t+1}) = 0 when s_{t+1} is the goal;
3. **critic**: the SVR V(s) regresses the TD target — the sample (s_t, y_t), y_t = r_t + γ V(s_{t+1})
   joins its training set (Ma et al.'s incremental step). It is what V(s_t) ← V(s_t) + δ_t
   would be for a table; the ε-insensitive loss leaves V unchanged when |δ_t| ≤ ε_critic
   (the sample joins the remaining set R, and is no support vector);
4. **actor**: the SVR p(s, a) on state-action inputs regresses the raised or lowered
   preference — the sample ((s_t, a_t), p(s_t, a_t) + β δ_t) joins its training set
   (Sutton & Barto's p(s_t, a_t) ← p(s_t, a_t) + β δ_t).

Both SVRs keep the ``max_samples`` most recent samples: when a training set is full, its
oldest sample is forgotten by Ma et al.'s decremental step before the new one is added (a
sliding window, the on-line use AOSVR's add-and-remove steps were made for). Without a window the training sets grow
by one sample per step — 200 000 samples per run, a 200 000² kernel matrix — which is the
limit of the method the table illustrates; the window bounds memory and time, and it bounds
the SV count of each SVR by ``max_samples`` (reported next to the counts).

The agent counts support vectors exactly as AOSVR defines them — training samples with
θ_i = α_i − α_i* ≠ 0, i.e. the margin set S and the error set E — of the critic, the actor
and both (``n_sv``), after every minibatch-sized chunk of steps.

The run is cut into chunks of ``samples_per_minibatch`` steps, only to evaluate it on the
fig-4.3 schedule: every chunk starts from a fresh reset (like a minibatch), the goal
restarts the env inside a chunk, and after each chunk greedy episodes (argmax_a p(s, a))
from the fixed start states measure the steps to the goal.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Callable, Dict, Optional

import numpy as np

from sbrl.agents.common import StateActionInputs, as_state, greedy_evaluation, make_env, state_bounds
from sbrl.fa.svr import OnlineSVR

log = logging.getLogger(__name__)

LogFn = Callable[[int, Dict[str, float]], None]


@dataclass
class SVRParams:
    """Hyperparameters of one online SVR: box constraint C, tube width ε, RBF γ_k on inputs
    standardised by the env's bounds (the one normalisation of :mod:`sbrl.kernels`)."""

    C: float
    epsilon: float
    gamma: float

    def build(self, bounds) -> OnlineSVR:
        return OnlineSVR(C=float(self.C), epsilon=float(self.epsilon), gamma=float(self.gamma), bounds=bounds)


@dataclass
class StepTimers:
    """Seconds per phase (logged as ``time_*``)."""

    env_step: float = 0.0
    action_selection: float = 0.0
    critic: float = 0.0
    actor: float = 0.0
    evaluation: float = 0.0

    def as_metrics(self) -> Dict[str, float]:
        return {f"time_{k}": v for k, v in self.__dict__.items()}


class SVRActorCriticAgent:
    """Actor-critic with an online-SVR critic V(s) and an online-SVR actor p(s, a).

    Parameters
    ----------
    env_cfg
        The ``env`` config group (discrete actions; bounds from the env).
    critic, actor : SVRParams
        The two SVRs' hyperparameters.
    exploration
        A policy with ``choose(q_of_state, n_actions, rng)`` and ``advance()``: the Gibbs
        softmax :class:`sbrl.policies.Softmax`, applied to the actor's preferences.
    rng, env_seed
        Action-selection stream and the seed of the first env reset.
    gamma : float
        Discount γ of the TD error.
    actor_step : float
        β, the actor's step size on δ.
    max_samples : int
        Training-set window of each SVR (oldest sample forgotten first).
    """

    def __init__(self, env_cfg, critic: SVRParams, actor: SVRParams, exploration, rng: np.random.Generator,
                 env_seed: int, gamma: float = 0.99, actor_step: float = 0.5, max_samples: int = 300):
        self.env_cfg = env_cfg
        self.env = make_env(env_cfg).unwrapped
        self.inputs = StateActionInputs(self.env)
        self.n_actions = self.inputs.n_actions
        low, high = state_bounds(self.env)
        self.critic = critic.build([low.tolist(), high.tolist()])
        self.actor = actor.build(self.inputs.bounds_list())
        self.exploration = exploration
        self.rng = rng
        self.env_seed = env_seed
        self.gamma = float(gamma)
        self.actor_step = float(actor_step)
        self.max_samples = int(max_samples)
        self._first_reset = True
        self._x_buffer = self.inputs.all_actions(np.zeros(len(low)))  # (A, ds + da), action columns fixed
        self.timers = StepTimers()
        self.n_steps = 0
        self.dropped_samples = 0

    @classmethod
    def from_config(cls, cfg) -> "SVRActorCriticAgent":
        from hydra.utils import instantiate

        from sbrl.seeding import child_seed, rng

        a = cfg.agent
        params = lambda c: SVRParams(C=c.C, epsilon=c.epsilon, gamma=c.gamma)
        return cls(cfg.env, params(a.critic), params(a.actor), instantiate(cfg.exploration),
                   rng(cfg.seed, "exploration"), child_seed(cfg.seed, "env"), gamma=a.discount,
                   actor_step=a.actor_step, max_samples=a.max_samples)

    # ----- the two function approximators ----------------------------------------------
    def values(self, states: np.ndarray) -> np.ndarray:
        """V(s) of the critic (0 before its first sample)."""
        return np.asarray(self.critic.predict(np.atleast_2d(states)), dtype=float)

    def preferences(self, states: np.ndarray) -> np.ndarray:
        """(n, A) action preferences p(s, a) of the actor (0 before its first sample)."""
        states = np.atleast_2d(states)
        return np.asarray(self.actor.predict(self.inputs.all_actions(states))).reshape(len(states), self.n_actions)

    #: What greedy evaluation maximises: the greedy policy of an actor-critic is argmax_a p(s, a).
    q_values = preferences

    def _preferences_one(self, state: np.ndarray) -> np.ndarray:
        x = self._x_buffer
        x[:, : len(state)] = state
        return np.asarray(self.actor.predict(x))

    @property
    def n_support(self) -> Dict[str, int]:
        """Support vectors (θ ≠ 0) of the critic, the actor and both."""
        c, a = self.critic.n_support_, self.actor.n_support_
        return {"critic": c, "actor": a, "total": c + a}

    # ----- one transition --------------------------------------------------------------
    def td_target(self, reward: float, next_state: np.ndarray, terminal: bool) -> float:
        """y_t = r_t + γ V(s_{t+1}), or r_t when s_{t+1} ends the episode (the goal)."""
        if terminal:
            return float(reward)
        return float(reward) + self.gamma * float(self.values(next_state)[0])

    def update(self, state: np.ndarray, action: int, reward: float, next_state: np.ndarray, terminal: bool,
               preference: Optional[float] = None) -> float:
        """Steps 2–4 for one transition; returns the TD error δ_t (before either update).

        ``preference`` is p(s_t, a_t) if the caller already has it (from acting)."""
        clock = time.perf_counter
        t0 = clock()
        y = self.td_target(reward, next_state, terminal)
        delta = y - float(self.values(state)[0])  # δ_t = r_t + γ V(s_{t+1}) − V(s_t)
        self._add(self.critic, state, y)  # critic: regress the TD target
        t1 = clock()
        x = self.inputs.pairs(np.asarray(state)[None], [action])[0]
        if preference is None:
            preference = float(self.actor.predict(x[None])[0])
        self._add(self.actor, x, preference + self.actor_step * delta)  # actor: p + β δ
        t2 = clock()
        self.timers.critic += t1 - t0
        self.timers.actor += t2 - t1
        return delta

    def _add(self, svr: OnlineSVR, x: np.ndarray, y: float) -> None:
        """Ma et al.'s decremental step on the oldest sample when the window is full, then
        their incremental step on the new one.

        An input already in the training set (mountain car's left wall repeats the state
        (−1.2, 0) exactly; :func:`_duplicate_of` also catches numerically equal ones) is
        replaced: its stale target is forgotten first, so the newest TD target stands for
        that input. AOSVR needs distinct inputs — two margin SVs at one
        input make Q_SS (kernel rows of the margin set) singular."""
        same = _duplicate_of(svr, x)
        if same is not None:
            svr.forget(same)
        elif svr.n_samples_ >= self.max_samples:
            svr.forget(0)
        try:
            svr.partial_fit(x, y)
        except np.linalg.LinAlgError:
            # Numerically dependent margin set (near-duplicate inputs): the bookkeeping stopped
            # half-way, so retrain on the samples before this one (rows are unchanged) and
            # drop it. Counted in ``dropped_samples``; rare.
            svr.fit(svr.X_[:-1], svr.y_[:-1])
            self.dropped_samples += 1

    # ----- one minibatch-sized chunk ---------------------------------------------------
    def collect(self, n_steps: int) -> Dict[str, float]:
        """``n_steps`` steps of acting and learning from a fresh reset (restart at the goal)."""
        env, clock, timers = self.env, time.perf_counter, self.timers
        seed = self.env_seed if self._first_reset else None
        self._first_reset = False
        s = as_state(env.reset(seed=seed)[0])
        rewards, goals, abs_delta = 0.0, 0, 0.0
        for _ in range(n_steps):
            t0 = clock()
            p = self._preferences_one(s)
            a = self.exploration.choose(lambda: p, self.n_actions, self.rng)
            t1 = clock()
            obs, r, terminated, _, _ = env.step(a)
            t2 = clock()
            timers.action_selection += t1 - t0
            timers.env_step += t2 - t1
            s2 = as_state(obs)
            abs_delta += abs(self.update(s, a, r, s2, terminated, preference=float(p[a])))
            rewards += r
            if terminated:
                goals += 1
                s = as_state(env.reset()[0])
            else:
                s = s2
        self.n_steps += n_steps
        sv = self.n_support
        return {"n_sv": float(sv["total"]), "n_sv_critic": float(sv["critic"]), "n_sv_actor": float(sv["actor"]),
                "n_samples_critic": float(self.critic.n_samples_), "n_samples_actor": float(self.actor.n_samples_),
                "collected_reward": rewards / n_steps, "goals_reached": float(goals),
                "mean_abs_td_error": abs_delta / n_steps, "dropped_samples": float(self.dropped_samples),
                "temperature": float(getattr(self.exploration, "temperature", np.nan))}

    def snapshot(self) -> Dict[str, np.ndarray]:
        """Both SVRs' support vectors, their θ and b (the learned functions, for ``.npz``)."""
        out = {}
        for name, svr in (("critic", self.critic), ("actor", self.actor)):
            if svr.n_samples_:
                out[f"{name}_support_vectors"] = svr.support_vectors_
                out[f"{name}_dual_coef"] = svr.dual_coef_
                out[f"{name}_intercept"] = np.float64(svr.intercept_)
        return out


def _duplicate_of(svr: OnlineSVR, x: np.ndarray, tol: float = 1e-6) -> Optional[int]:
    """Index of a training input of ``svr`` that its own (RBF) kernel cannot tell from ``x``
    (k(x, x_i) > 1 − ``tol``), else None."""
    if svr.n_samples_ == 0:
        return None
    k = svr.kernel_to_samples(x)
    i = int(np.argmax(k))
    return i if k[i] > 1.0 - tol else None


def run_svr_actor_critic(agent: SVRActorCriticAgent, n_chunks: int, chunk: int, start_states: np.ndarray,
                         max_steps: int, log_metrics: LogFn, metric: str = "steps", progress=None) -> None:
    """Learn online for ``n_chunks`` × ``chunk`` steps, evaluating greedily after each chunk
    (step = chunk index, as a minibatch index; step 0 is the untrained agent)."""
    key = {"steps": "steps", "mean_reward": "mean_reward", "return": "returns"}[metric]
    first = greedy_evaluation(agent.env_cfg, agent.q_values, start_states, max_steps)
    log_metrics(0, {metric: float(np.mean(first[key])), "n_sv": 0.0, "n_sv_critic": 0.0, "n_sv_actor": 0.0})
    for m in range(1, n_chunks + 1):
        t0 = time.perf_counter()
        metrics = agent.collect(chunk)
        agent.exploration.advance()
        t1 = time.perf_counter()
        result = greedy_evaluation(agent.env_cfg, agent.q_values, start_states, max_steps)
        t2 = time.perf_counter()
        agent.timers.evaluation += t2 - t1
        metrics[metric] = float(np.mean(result[key]))
        metrics["learn_seconds"] = t1 - t0
        log_metrics(m, metrics)
        log.info("chunk %d/%d: %s %.1f, SVs %d (critic %d, actor %d), |delta| %.3f, tau %.3f, %.1fs",
                 m, n_chunks, metric, metrics[metric], metrics["n_sv"], metrics["n_sv_critic"],
                 metrics["n_sv_actor"], metrics["mean_abs_td_error"], metrics["temperature"], t2 - t0)
        if progress is not None:
            progress.update(1)
    log_metrics(n_chunks, agent.timers.as_metrics())
