"""Minibatch fitted-Q learning: RVM-RL (Algorithm 2) and, with ``fa=nn``, neural fitted Q.

One minibatch, top to bottom (Figure 4.1):

1. **collect** N samples (s, a, r, s') with ε-greedy on the target FA; on reaching the
   goal (termination) the env restarts from a random state and collection goes on;
2. **targets**: y = r + γ max_a Q_FA(s', a) (Q-learning; y = r at a terminal state);
   the stored snapshot transitions are added with targets recomputed the same way.
   Algorithm 2 writes the target as Q_{w,α,β}; ``bellman_target="last_rvm"`` reads the
   subscripts as naming the last accepted minibatch RVM (reading ``target_last_rvm``);
   the primary reading is the target FA that "shapes the target function approximator
   for the next Q value estimation" (§4.1);
3. **train** a new FA: for RVM-RL a fresh RVM whose initial bases are the transferred RVs
   (``fit(X, y, initial_basis=X_transfer, initial_targets=y_transfer)``); for neural
   fitted Q the same network, warm-started, for a few SCG iterations;
4. **evaluate** it by its training RMSE and **filter** (:mod:`sbrl.heuristics`);
5. if accepted, **blend** it into the target FA and **store** its RVs for transfer;
6. decay ε (× c_ε, down to a floor) and run the greedy evaluation episodes.

**TD divergence.** Fitted Q with function approximation can diverge (Q, and with it the
Bellman targets, grow without bound). As in the online agent (:mod:`sbrl.agents.online_sarsa`),
a minibatch whose targets are not finite or exceed ``DIVERGED_FACTOR`` × max|r| / (1 − γ)
(:func:`sbrl.agents.common.diverges`) stops learning: from then on no FA is trained, the
target FA stays as it was, the run goes on collecting and evaluating with it (its curve
has the length of every other run's), ``diverged_at`` records the minibatch, and the
logged ``diverged`` is 1 (``train_rmse`` and ``target_mean`` NaN) from it on.

The env is stepped unwrapped (no gymnasium wrappers in the inner loop); each minibatch
starts from a fresh reset, so the minibatch boundary is the only truncation.
"""

from __future__ import annotations

import logging
import time
import warnings
from dataclasses import dataclass, field
from typing import Callable, Dict, Optional

import numpy as np
from sklearn.base import clone
from sklearn.exceptions import ConvergenceWarning

from sbrl.agents.common import StateActionInputs, Transitions, as_state, diverges, greedy_evaluation, make_env
from sbrl.policies import EpsilonGreedy

log = logging.getLogger(__name__)

LogFn = Callable[[int, Dict[str, float]], None]


@dataclass
class Timers:
    """Seconds spent in each phase of a run (logged; read by ``make bench``)."""

    env_step: float = 0.0
    action_selection: float = 0.0
    fit: float = 0.0
    targets: float = 0.0
    evaluation: float = 0.0
    n_env_steps: int = 0
    n_action_selections: int = 0

    def as_metrics(self) -> Dict[str, float]:
        return {f"time_{k}": v for k, v in self.__dict__.items() if k.startswith(("env", "action", "fit", "targets", "eval"))}


@dataclass
class FittedQAgent:
    """Fitted-Q iteration over minibatches with pluggable FA and heuristics.

    ``fa`` is an estimator template (``RVM``, ``FixedBasisRVM``, ``MLPQNetwork``): cloned
    for every minibatch unless ``warm_start`` (then trained in place, as NFQ's network).
    ``filter``/``blend``/``transfer`` are the heuristics of :mod:`sbrl.heuristics`.
    """

    env_cfg: object
    fa: object
    filter: object
    blend: object
    transfer: object
    exploration: EpsilonGreedy
    rng: np.random.Generator
    env_seed: int
    gamma: float = 0.99
    samples_per_minibatch: int = 1000
    warm_start: bool = False
    kernel_gamma: Optional[float] = None  # the target expansion's kernel width (RVM arms)
    bellman_target: str = "fa"  # "fa" (the target FA) or "last_rvm" (the last accepted RVM)
    timers: Timers = field(default_factory=Timers)

    def __post_init__(self) -> None:
        self.env = make_env(self.env_cfg).unwrapped
        self.inputs = StateActionInputs(self.env)
        self.n_actions = self.inputs.n_actions
        self.target = self.blend.initial_target(self.kernel_gamma, self.inputs.bounds_list())
        self._first_reset = True
        self._x_buffer = self.inputs.all_actions(np.zeros(len(self.inputs.bounds[0]) - 1))
        self.last_model = None
        self.last_accepted = None  # the last minibatch model the filter accepted
        self.max_abs_reward = 0.0  # max |r| collected: the return bound max|r| / (1 − γ)
        self.minibatches = 0
        self.diverged_at: Optional[int] = None  # the minibatch at which the targets diverged

    # ----- Q of the target FA ----------------------------------------------------------
    def q_values(self, states: np.ndarray) -> np.ndarray:
        """(n, A) Q values of the target FA (0 before anything was learned)."""
        states = np.atleast_2d(states)
        if self.target is None:  # nothing accepted yet (neural fitted Q before its first fit)
            return np.zeros((len(states), self.n_actions))
        return np.asarray(self.target.predict(self.inputs.all_actions(states))).reshape(len(states), self.n_actions)

    def _q_one(self, state: np.ndarray) -> np.ndarray:
        if self.target is None:
            return np.zeros(self.n_actions)
        x = self._x_buffer  # the (A, ds + da) inputs of this state, action columns fixed
        x[:, : len(state)] = state
        return np.asarray(self.target.predict(x))

    # ----- one minibatch ---------------------------------------------------------------
    def collect(self) -> Transitions:
        n, env, rng, timers = self.samples_per_minibatch, self.env, self.rng, self.timers
        ds = len(self.inputs.bounds[0]) - self.inputs.action_values.shape[1]
        S, S2 = np.zeros((n, ds)), np.zeros((n, ds))
        A, R, T = np.zeros(n, dtype=int), np.zeros(n), np.zeros(n, dtype=bool)
        seed = self.env_seed if self._first_reset else None
        self._first_reset = False
        s = as_state(env.reset(seed=seed)[0])
        clock = time.perf_counter
        for t in range(n):
            t0 = clock()
            a = self.exploration.choose(lambda: self._q_one(s), self.n_actions, rng)
            t1 = clock()
            obs, r, terminated, _, _ = env.step(a)
            t2 = clock()
            timers.action_selection += t1 - t0
            timers.env_step += t2 - t1
            s2 = as_state(obs)
            S[t], A[t], R[t], S2[t], T[t] = s, a, r, s2, terminated
            s = as_state(env.reset()[0]) if terminated else s2
        timers.n_env_steps += n
        timers.n_action_selections += n
        return Transitions(S, A, R, S2, T)

    def bellman_targets(self, batch: Transitions) -> np.ndarray:
        """y = r + γ max_a Q(s', a), and y = r where s' is terminal (Q-learning); Q is the
        target FA's, or the last accepted RVM's (``bellman_target="last_rvm"``; 0 before
        any was accepted)."""
        if self.bellman_target == "last_rvm":
            states = np.atleast_2d(batch.next_states)
            if self.last_accepted is None:
                future = np.zeros(len(states))
            else:
                q = np.asarray(self.last_accepted.predict(self.inputs.all_actions(states)))
                future = q.reshape(len(states), self.n_actions).max(axis=1)
        else:
            future = self.q_values(batch.next_states).max(axis=1)
        return batch.rewards + self.gamma * np.where(batch.terminals, 0.0, future)

    def train(self, batch: Transitions) -> Dict[str, float]:
        """Steps 2–5 of Algorithm 2 on one collected batch; returns its summary metrics."""
        t0 = time.perf_counter()
        self.minibatches += 1
        self.max_abs_reward = max(self.max_abs_reward, float(np.max(np.abs(batch.rewards), initial=0.0)))
        X, y = self.inputs.pairs(batch.states, batch.actions), self.bellman_targets(batch)
        stored = self.transfer.transitions()
        if stored is not None:
            X0, y0 = self.inputs.pairs(stored.states, stored.actions), self.bellman_targets(stored)
        if self.diverged_at is None and diverges(y if stored is None else np.concatenate([y, y0]),
                                                 self.max_abs_reward, self.gamma):
            self.diverged_at = self.minibatches
        if self.diverged_at is not None:  # learning has stopped (module docstring)
            self.timers.targets += time.perf_counter() - t0
            return {"train_rmse": float("nan"), "accepted": 0.0, "epsilon": self.exploration.epsilon,
                    "fit_seconds": 0.0, "target_mean": float("nan"), "diverged": 1.0, **self._basis_metrics()}
        t1 = time.perf_counter()
        model = self.fa if self.warm_start else clone(self.fa)
        # The chapter configs cap each RVM fit at the dissertation's 100 iterations: a fit the
        # cap stops is expected, and recorded per minibatch ("converged") instead of warned.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            if stored is not None:
                model.fit(X, y, initial_basis=X0, initial_targets=y0)
                X_all, y_all = np.vstack([X, X0]), np.concatenate([y, y0])
                pool = Transitions.concatenate([batch, stored])
            else:
                model.fit(X, y)
                X_all, y_all, pool = X, y, batch
        t2 = time.perf_counter()
        rmse = float(np.sqrt(np.mean((np.asarray(model.predict(X_all)) - y_all) ** 2)))
        accepted = self.filter.accept(rmse, y_all)
        if accepted:
            self.last_accepted = model
            self.target = self.blend.apply(self.target, model)
            if hasattr(model, "relevance_vectors_"):
                self.transfer.store(model.relevance_vectors_, X_all, pool)
        self.last_model = model
        self.timers.targets += t1 - t0
        self.timers.fit += t2 - t1
        metrics = {"train_rmse": rmse, "accepted": float(accepted), "epsilon": self.exploration.epsilon,
                   "fit_seconds": t2 - t1, "target_mean": float(np.mean(y)), "diverged": 0.0}
        if hasattr(model, "relevance_vectors_"):
            metrics["new_rv"] = float(len(model.relevance_vectors_))
        if hasattr(model, "converged_"):
            metrics["converged"] = float(model.converged_)  # 0: stopped by max_iter
        if stored is not None and hasattr(model, "relevance_indices_"):
            # the transferred RVs (rows len(X).. of the fit) that stay RVs of the new fit
            metrics["transferred"] = float(len(X0))
            metrics["transferred_kept"] = float(np.sum(np.asarray(model.relevance_indices_) >= len(X)))
        metrics.update(self._basis_metrics())
        return metrics

    def _basis_metrics(self) -> Dict[str, float]:
        """The target expansion's bases (``n_rv``) and those with |w| > 1e-5 (``n_active_rv``)."""
        if self.target is not None and hasattr(self.target, "weights") and hasattr(self.target, "n_active"):
            return {"n_rv": float(len(self.target)), "n_active_rv": float(self.target.n_active())}
        return {}

    def evaluate(self, start_states: np.ndarray, max_steps: int, record: bool = False) -> dict:
        t0 = time.perf_counter()
        result = greedy_evaluation(self.env_cfg, self.q_values, start_states, max_steps, record=record)
        self.timers.evaluation += time.perf_counter() - t0
        return result

    @property
    def model(self):
        """The target FA: what the agent acts with (``sbrl.fa.load_npz`` reloads its snapshot)."""
        return self.target


def run_fitted_q(agent: FittedQAgent, n_minibatches: int, start_states: np.ndarray, max_steps: int,
                 log_metrics: LogFn, metric: str, progress=None) -> None:
    """The learning loop: ``n_minibatches`` of collect → train → evaluate, logged per minibatch
    (step = minibatch index; step 0 is the untrained agent)."""
    first = agent.evaluate(start_states, max_steps)
    log_metrics(0, {metric: float(np.mean(first[_key(metric)]))})
    accepted = []
    for m in range(1, n_minibatches + 1):
        batch = agent.collect()
        metrics = agent.train(batch)
        agent.exploration.advance()
        result = agent.evaluate(start_states, max_steps)
        metrics[metric] = float(np.mean(result[_key(metric)]))
        metrics["collected_reward"] = float(np.mean(batch.rewards))
        metrics["goals_reached"] = float(np.sum(batch.terminals))
        log_metrics(m, metrics)
        accepted.append(bool(metrics["accepted"]))
        bases = f", {int(metrics['n_rv'])} RVs" if "n_rv" in metrics else ""  # none for the NN
        log.info("minibatch %d/%d: %s %.3f, rmse %.3f%s, eps %.3f%s", m, n_minibatches, metric,
                 metrics[metric], metrics["train_rmse"], "" if metrics["accepted"] else " (filtered)",
                 metrics["epsilon"], bases)
        if progress is not None:
            progress.update(1)
    # the filter's record: the share of minibatches whose fit it accepted, and the last one
    # it accepted (0: none) — after it every fit was rejected and the policy stayed frozen
    last = max((i + 1 for i, ok in enumerate(accepted) if ok), default=0)
    summary = {"accept_rate": float(np.mean(accepted)) if accepted else 0.0, "last_accepted": float(last),
               "diverged_minibatch": float(agent.diverged_at or 0)}  # 0: never diverged
    log_metrics(n_minibatches, {**agent.timers.as_metrics(), **summary})


def _key(metric: str) -> str:
    return {"steps": "steps", "mean_reward": "mean_reward", "return": "returns"}[metric]
