"""A chain with one continuous action, the jump, for Figure 5.2 (``sbrl/ContinuousChain-v0``).

Section 5.2.2 shows "Multi-modal Q function approximation with RVM-RL" on a problem it does
not describe, with a "State 4" and real-valued actions.  This env is sbrl's choice of such a
problem: small, with discrete states that can be drawn as Q curves, one real-valued action,
and an optimal Q function with two separate maxima in the action at every interior state
(one per end of the chain), known exactly (:func:`optimal_q`).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sbrl.envs._common import option

__all__ = ["ContinuousChainEnv", "move_of", "optimal_q", "optimal_values"]


def move_of(action, max_move: int) -> np.ndarray:
    """The move of each action: ``k·a`` rounded to the nearest integer, halves away from zero
    (``sign(k a) · floor(|k a| + 1/2)``), for actions clipped to [-1, 1].  Works elementwise on
    arrays (the action grid of :func:`optimal_q`) as on one action."""
    x = int(max_move) * np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
    return (np.sign(x) * np.floor(np.abs(x) + 0.5)).astype(np.int64)


class ContinuousChainEnv(gym.Env):
    """A chain of ``n_states`` discrete states with goals at both ends and a continuous jump.

    States s in {0, ..., N-1} (N = ``n_states``); the two ends 0 and N-1 are goals (terminal),
    the states 1..N-2 are the interior.

    Spaces
        observation ``Box(0, N-1, (1,), float64)``: the state index s as a float.
        action ``Box(-1, 1, (1,), float64)``: the jump a; ``a < 0`` is to the left.  Values
        outside [-1, 1] (±inf included) are clipped; an action of another shape than (1,) or a
        NaN is refused (``ValueError``).

    Dynamics (deterministic).  The move is m = round(k·a) states (k = ``max_move``, rounded to
    the nearest integer, halves away from zero: :func:`move_of`), so move m is taken by the
    actions with |k·a - m| < 1/2 (and k·a = m ± 1/2 goes to the move farther from 0), an
    interval of width 1/k (half that at the faces ±1).  The agent lands
    on t = s + m; the ends are walls behind the goals, and a move past an end bounces off it::

        s' = t                 if 0 <= t <= N-1
        s' = -t                if t < 0            (past the left end)
        s' = 2(N-1) - t        if t > N-1          (past the right end)

    so a goal is reached only by a move that stops exactly on it (with k <= N-1 a bounce
    always lands in the interior).

    Reward: ``left_reward`` on landing on state 0, ``right_reward`` on landing on state N-1,
    ``step_reward`` on every other step (the reward of the step that reaches a goal is that
    goal's alone).

    Termination: landing on either end.  Truncation: registered ``max_episode_steps=50``.

    Start state: uniform over the interior 1..N-2 (the env's ``np_random``);
    ``reset(options={"start_state": s})`` with an interior s sets it.

    Defaults and their optimal Q (N = 10, k = 9, rewards 0.5 left, 1 right, -1 per step): every
    interior state reaches both ends in one jump, so with a discount γ the optimal value of
    every interior state is 1 (``right_reward``) and, for an interior s (:func:`optimal_q`),

        Q*(s, a) = 0.5        if round(9a) = -s        (land on the left end)
        Q*(s, a) = 1          if round(9a) = 9 - s     (land on the right end)
        Q*(s, a) = -1 + γ     otherwise                (one step lost: -0.01 for γ = 0.99)

    two maxima in the action at every interior state, one per end, a distance (N-1)/k = 1
    apart (from state 4: a in (-0.5, -0.389] and a in [0.5, 0.611)).  Their heights differ:
    the global one (the right end) is the farther one from the left half of the chain.

    Arguments
        ``n_states``: integer >= 3 (default 10).
        ``max_move``: k, the move of the full jump a = ±1; integer in [1, N-1] (default None:
        N-1, every state reachable in one jump).
        ``left_reward``, ``right_reward``, ``step_reward``: finite numbers (defaults 0.5, 1,
        -1).

    Attributes
        ``n_states``, ``max_move``, ``left_reward``, ``right_reward``, ``step_reward``,
        ``state_bounds`` = (array([0.]), array([N-1.])) (the observation's bounds),
        ``state`` (the current index).  ``next_state(s, m)``, ``reward_of(s, m)`` and
        ``transition_table()`` give the model by move; :func:`optimal_q` the exact Q*.

    Info: ``{"move": m}``, the move of the step.
    """

    metadata = {"render_modes": [], "render_fps": 4}

    def __init__(
        self,
        n_states: int = 10,
        max_move: int | None = None,
        left_reward: float = 0.5,
        right_reward: float = 1.0,
        step_reward: float = -1.0,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode must be None for ContinuousChain, got {render_mode!r}")
        if isinstance(n_states, bool) or not isinstance(n_states, (int, np.integer)) or n_states < 3:
            raise ValueError(f"n_states must be an integer >= 3, got {n_states!r}")
        n = int(n_states)
        if max_move is None:
            max_move = n - 1
        if isinstance(max_move, bool) or not isinstance(max_move, (int, np.integer)) or not 1 <= max_move <= n - 1:
            raise ValueError(f"max_move must be an integer in [1, n_states - 1 = {n - 1}], got {max_move!r}")
        rewards = {"left_reward": left_reward, "right_reward": right_reward, "step_reward": step_reward}
        for name, value in rewards.items():
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                    or not math.isfinite(value):
                raise ValueError(f"{name} must be a finite number, got {value!r}")
        self.render_mode = None
        self.n_states = n
        self.max_move = int(max_move)
        self.left_reward = float(left_reward)
        self.right_reward = float(right_reward)
        self.step_reward = float(step_reward)
        self.observation_space = spaces.Box(0.0, float(n - 1), shape=(1,), dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float64)
        self.state_bounds = (np.array([0.0]), np.array([float(n - 1)]))
        self.state = 1

    # the model -------------------------------------------------------------------------------
    def is_terminal(self, s: int) -> bool:
        return s == 0 or s == self.n_states - 1

    def next_state(self, s: int, m: int) -> int:
        """s' after move m from state s (the bounce off the walls behind the ends)."""
        t, last = int(s) + int(m), self.n_states - 1
        if t < 0:
            return -t
        if t > last:
            return 2 * last - t
        return t

    def reward_of(self, s: int, m: int) -> float:
        """The reward of move m from state s."""
        t = self.next_state(s, m)
        if t == 0:
            return self.left_reward
        if t == self.n_states - 1:
            return self.right_reward
        return self.step_reward

    def transition_table(self) -> tuple[np.ndarray, np.ndarray]:
        """(next_state[s, j], reward[s, j]) for every state s and move m = j - k (j = 0..2k).
        Rows of the terminal states 0 and N-1 are filled as if they were left (never used)."""
        k = self.max_move
        nxt = np.empty((self.n_states, 2 * k + 1), dtype=np.int64)
        rew = np.empty((self.n_states, 2 * k + 1), dtype=np.float64)
        for s in range(self.n_states):
            for j in range(2 * k + 1):
                nxt[s, j] = self.next_state(s, j - k)
                rew[s, j] = self.reward_of(s, j - k)
        return nxt, rew

    # gymnasium API ---------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        start = option(options, "start_state")
        if start is None:
            self.state = int(self.np_random.integers(1, self.n_states - 1))
        else:
            if isinstance(start, bool) or not isinstance(start, (int, np.integer)) \
                    or not 1 <= start <= self.n_states - 2:
                raise ValueError(f"start_state must be an interior state, an integer in "
                                 f"[1, {self.n_states - 2}], got {start!r}")
            self.state = int(start)
        return np.array([float(self.state)]), {}

    def step(self, action):
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (1,):
            raise ValueError(f"action must have shape (1,), got {a.shape}")
        if np.isnan(a).any():
            raise ValueError("action is NaN")
        m = int(move_of(a[0], self.max_move))
        r = self.reward_of(self.state, m)
        self.state = self.next_state(self.state, m)
        return np.array([float(self.state)]), r, self.is_terminal(self.state), False, {"move": m}


def optimal_values(env: ContinuousChainEnv, gamma: float, tol: float = 1e-12, max_iter: int = 10_000) -> np.ndarray:
    """V*(s) of every state by value iteration over the 2k + 1 moves (the action enters the
    model only through its move), V* = 0 at the terminal ends; to ``tol`` (sup norm)."""
    env = getattr(env, "unwrapped", env)
    if not 0.0 <= float(gamma) < 1.0:
        raise ValueError(f"gamma must be in [0, 1), got {gamma!r}")
    nxt, rew = env.transition_table()
    interior = np.arange(1, env.n_states - 1)
    V = np.zeros(env.n_states)
    for _ in range(int(max_iter)):
        Q = rew + float(gamma) * np.where(np.vectorize(env.is_terminal)(nxt), 0.0, V[nxt])
        V_new = np.zeros(env.n_states)
        V_new[interior] = Q[interior].max(axis=1)
        if np.max(np.abs(V_new - V)) <= tol:
            return V_new
        V = V_new
    raise RuntimeError(f"value iteration did not reach {tol} in {max_iter} sweeps")


def optimal_q(env: ContinuousChainEnv, gamma: float, actions) -> np.ndarray:
    """Q*(s, a) on an action grid: ``(n_states, len(actions))``, Q*(s, a) = R(s, m) +
    γ V*(s') with m = round(k a) (:func:`move_of`) and V* from :func:`optimal_values`; the rows
    of the terminal states 0 and N-1 are NaN (no action is taken there)."""
    env = getattr(env, "unwrapped", env)
    V = optimal_values(env, gamma)
    nxt, rew = env.transition_table()
    terminal = np.vectorize(env.is_terminal)(nxt)
    q_move = rew + float(gamma) * np.where(terminal, 0.0, V[nxt])  # (N, 2k + 1)
    j = move_of(np.asarray(actions, dtype=np.float64).ravel(), env.max_move) + env.max_move
    Q = q_move[:, j]
    Q[[0, env.n_states - 1]] = np.nan
    return Q
