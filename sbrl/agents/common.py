"""What every agent shares: state-action inputs, transition batches, greedy evaluation.

Greedy evaluation starts from fixed start states, or, for an env that cannot be reset into
a given state (``seeded_starts``: the Box2D tasks), from fixed reset seeds.

Q functions here are over discrete actions. Two input layouts (section 3.2):
- state-action inputs x = (s, a), one FA output: Q(s, a) = f(x) (RVM-RL, NN, GPTD);
- state inputs and one output per action: Q(s, ·) = f(s) (moRVM-RL, eq. 3.1).
:class:`StateActionInputs` builds the first; the action enters the input as the
dissertation's action value (mountain car −1, 0, +1; the pole's force in N), so the
normalised RBF kernel sees it on the same scale as the state (each input standardised by
the uniform moments of its bounds, :mod:`sbrl.kernels`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence, Tuple

import gymnasium as gym
import numpy as np

import sbrl.envs  # noqa: F401  (registers the sbrl/ ids)

#: TD divergence: a Bellman target beyond this many times the largest return max|r| / (1 − γ)
#: (no policy's Q can exceed that return) is divergence beyond doubt (:func:`diverges`).
DIVERGED_FACTOR = 1e6


def diverges(targets, max_abs_reward: float, discount: float) -> bool:
    """Whether Bellman ``targets`` (an array, or one float) show TD divergence: any not
    finite, or beyond :data:`DIVERGED_FACTOR` × max|r| / (1 − γ) (no bound for γ = 1 or before
    a reward ≠ 0)."""
    if isinstance(targets, float):  # one target (the online agents, once per step): no array
        biggest = abs(targets)
        if not math.isfinite(biggest):
            return True
    else:
        targets = np.asarray(targets, dtype=float)
        if not np.all(np.isfinite(targets)):
            return True
        biggest = np.max(np.abs(targets), initial=0.0)
    if discount >= 1.0 or max_abs_reward <= 0.0:
        return False
    return bool(biggest > DIVERGED_FACTOR * max_abs_reward / (1.0 - discount))


def make_env(env_cfg) -> gym.Env:
    """The environment of a config's ``env`` group (without gymnasium's passive checker)."""
    kwargs = dict(env_cfg.get("kwargs") or {})
    if env_cfg.get("max_episode_steps") is not None:
        kwargs["max_episode_steps"] = int(env_cfg.max_episode_steps)
    return gym.make(str(env_cfg.id), disable_env_checker=True, **kwargs)


def action_values(env: gym.Env) -> np.ndarray:
    """(A, 1) the dissertation's value of each discrete action (index → value)."""
    base = env.unwrapped
    values = getattr(base, "actions", None)
    if values is None:
        values = getattr(base, "forces", None)
    if values is None:
        values = np.arange(env.action_space.n)
    return np.asarray(values, dtype=float).reshape(-1, 1)


def state_bounds(env: gym.Env) -> Tuple[np.ndarray, np.ndarray]:
    low, high = env.unwrapped.state_bounds
    return np.asarray(low, dtype=float), np.asarray(high, dtype=float)


def as_state(obs) -> np.ndarray:
    """An observation (int for Discrete spaces, array for Box) as a float state vector."""
    return np.atleast_1d(np.asarray(obs, dtype=float))


class StateActionInputs:
    """Builds FA inputs x = (s, a) for discrete actions with known bounds."""

    def __init__(self, env: gym.Env):
        self.action_values = action_values(env)
        self.n_actions = len(self.action_values)
        s_low, s_high = state_bounds(env)
        a_low, a_high = self.action_values.min(axis=0), self.action_values.max(axis=0)
        a_high = np.where(a_high > a_low, a_high, a_low + 1.0)
        self.bounds = (np.concatenate([s_low, a_low]), np.concatenate([s_high, a_high]))

    def bounds_list(self):
        """The bounds as plain lists (for an FA's ``bounds`` hyperparameter)."""
        return [self.bounds[0].tolist(), self.bounds[1].tolist()]

    def pairs(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """(n, ds + da) inputs of the given (state, action index) pairs."""
        states = np.asarray(states, dtype=float).reshape(len(actions), -1)
        return np.hstack([states, self.action_values[np.asarray(actions, dtype=int)]])

    def all_actions(self, states: np.ndarray) -> np.ndarray:
        """(n · A, ds + da) inputs: every action for each state, state-major."""
        states = np.atleast_2d(np.asarray(states, dtype=float))
        n = len(states)
        return np.hstack([np.repeat(states, self.n_actions, axis=0), np.tile(self.action_values, (n, 1))])


@dataclass
class Transitions:
    """A batch of samples (s_t, a_t, r_t, s_{t+1}, terminal_t) as arrays."""

    states: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_states: np.ndarray
    terminals: np.ndarray

    def __len__(self) -> int:
        return len(self.rewards)

    def take(self, index) -> "Transitions":
        return Transitions(self.states[index], self.actions[index], self.rewards[index],
                           self.next_states[index], self.terminals[index])

    @staticmethod
    def concatenate(parts: Sequence["Transitions"]) -> "Transitions":
        parts = [p for p in parts if len(p)]
        if not parts:
            raise ValueError("nothing to concatenate")
        return Transitions(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                             ("states", "actions", "rewards", "next_states", "terminals")))


QValues = Callable[[np.ndarray], np.ndarray]  # states (n, ds) -> Q values (n, A)


def seeded_starts(env: gym.Env) -> bool:
    """Whether ``env`` cannot be reset into a given state (its ``seeded_starts`` attribute,
    the Box2D tasks of :mod:`sbrl.envs.box2d`): then the evaluation's start "states" are
    reset seeds (:func:`fixed_start_states`, :func:`greedy_evaluation`)."""
    return bool(getattr(env.unwrapped, "seeded_starts", False))


def _start_seeds(start_states: np.ndarray) -> np.ndarray:
    """The (n, 1) start "states" of a seeded-starts env as integer reset seeds."""
    seeds = np.asarray(start_states, dtype=float)
    if seeds.ndim != 2 or seeds.shape[1] != 1 or np.any(seeds != np.round(seeds)) or np.any(seeds < 0):
        raise ValueError(f"an env with seeded starts takes (n, 1) non-negative integer reset seeds as its "
                         f"start states (got an array of shape {seeds.shape})")
    return seeds[:, 0].astype(np.int64)


def greedy_evaluation(env_cfg, q_values: QValues, start_states: np.ndarray, max_steps: int,
                      record: bool = False) -> dict:
    """Greedy episodes from fixed start states, all stepped together (one batched Q call
    per step). Returns per-episode ``steps`` (to termination; ``max_steps`` if never),
    ``returns``, ``mean_reward`` (return / steps) and, with ``record``, ``trajectories``
    (a list of (steps + 1, ds) state arrays).

    Each episode starts by ``reset(seed=0, options={"start_state": s})``; for an env with
    :func:`seeded_starts` (it has no settable start state) the rows of ``start_states`` are
    (n, 1) reset seeds instead and each episode starts by ``reset(seed=s)`` — the same
    episode for the same seed and policy."""
    start_states = np.atleast_2d(np.asarray(start_states, dtype=float))
    envs = [make_env(env_cfg).unwrapped for _ in start_states]
    if envs and seeded_starts(envs[0]):
        states = np.stack([as_state(e.reset(seed=int(seed))[0]) for e, seed in zip(envs, _start_seeds(start_states))])
    else:
        states = np.stack([as_state(e.reset(seed=0, options={"start_state": s})[0])
                           for e, s in zip(envs, start_states)])
    n = len(envs)
    steps = np.full(n, max_steps)
    returns = np.zeros(n)
    alive = np.ones(n, dtype=bool)
    paths = [[s.copy()] for s in states] if record else None
    for t in range(max_steps):
        idx = np.flatnonzero(alive)
        if len(idx) == 0:
            break
        actions = np.asarray(q_values(states[idx])).argmax(axis=1)
        for i, a in zip(idx, actions):
            obs, reward, terminated, _, _ = envs[i].step(int(a))
            states[i] = as_state(obs)
            returns[i] += reward
            if record:
                paths[i].append(states[i].copy())
            if terminated:
                alive[i] = False
                steps[i] = t + 1
    for e in envs:
        e.close()
    out = {"steps": steps, "returns": returns, "mean_reward": returns / steps}
    if record:
        out["trajectories"] = [np.array(p) for p in paths]
    return out


def fixed_start_states(env_cfg, n: int, seed: int = 12345) -> np.ndarray:
    """``n`` start states drawn by the env's own reset distribution from a fixed seed:
    the same evaluation states for every run and arm of a figure. For an env with
    :func:`seeded_starts` the (n, 1) reset seeds themselves (the same numbers that draw
    the states of the others), which :func:`greedy_evaluation` resets with."""
    env = make_env(env_cfg)
    rng = np.random.default_rng(seed)
    if seeded_starts(env):
        env.close()
        return np.array([[float(rng.integers(2**31 - 1))] for _ in range(n)])
    states = np.stack([as_state(env.reset(seed=int(rng.integers(2**31 - 1)))[0]) for _ in range(n)])
    env.close()
    return states
