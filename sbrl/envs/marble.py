"""The continuous 1-D "marble" problem of chapter 3 (``sbrl/Marble-v0``)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sbrl.envs._common import as_state, option

#: Action index -> the dissertation's action value a.
ACTIONS = (-1.0, 0.0, 1.0)
#: Integration step Δt (section 3.3).
DT = 0.1
#: Friction coefficient f_r (section 3.3).
FRICTION = 0.2
#: Walls at x = ±X_MAX (section 3.3: "position x is a scalar in [-5, 5]").
X_MAX = 5.0
#: Terminal speed 2 / f_r: |v| <= V_MAX is invariant under the dynamics (the push is 2a).
V_MAX = 2.0 / FRICTION
#: Rewarded region -1 < x < 1.
GOAL_HALF_WIDTH = 1.0


class MarbleEnv(gym.Env):
    """The continuous-state problem of Lee (2017), section 3.3 (Figure 3.4).

    A marble on a line between two walls, pushed left, not at all, or right against friction.

    Spaces
        observation ``Box([-5, -10], [5, 10], float64)``: (x, v).  The velocity bound is a hard
        one: with push 2a and friction f_r = 0.2 the terminal speed is 2/f_r = 10, and
        |v| <= 10 is invariant.
        action ``Discrete(3)``: index 0, 1, 2 -> a = -1, 0, +1 (``ACTIONS``).

    Dynamics, Δt = 0.1, f_r = 0.2 (the dissertation's equations)::

        while -5 < x < 5:   x' = x + v Δt
                            v' = v + (2a - f_r v) Δt
        otherwise:          x' = clip(x, -5, 5),  v' = 0

    Two readings had to be made, both recorded here:

    * If the update carries x onto or past a wall, x' is clipped to ±5 and v' = 0 on that
      step (the literal equations would report x outside [-5, 5] for one step and clip it on
      the next; the dissertation states x lies in [-5, 5]).
    * ``absorbing_walls=True`` (default): the "otherwise" branch holds the marble at the wall
      with v = 0 for the rest of the episode, as the equations read.  With
      ``absorbing_walls=False`` the marble can be pushed away from a wall (inelastic walls:
      the update always runs; only a step that carries x strictly past ±5 clips x and zeroes
      v) -- not the dissertation's equation, offered for comparison.

    Reward ``R(s, a) = 1 if -1 < x < 1 else 0``, on the state *before* the step.

    Termination: never (non-episodic).  Truncation: registered ``max_episode_steps=500``
    ("the maximum time step is set to 500").

    Start state: x ~ U(-5, 5), v = 0 (the dissertation does not say); the ``start_state``
    kwarg or ``reset(options={"start_state": (x, v)})`` sets it.

    Attributes
        ``state_bounds`` = (array([-5, -10]), array([5, 10])) (equal to the observation box),
        ``actions`` = (-1.0, 0.0, 1.0).
    """

    metadata = {"render_modes": [], "render_fps": 10}

    actions = ACTIONS

    def __init__(
        self,
        absorbing_walls: bool = True,
        start_state: tuple[float, float] | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode must be None for Marble, got {render_mode!r}")
        self.render_mode = None
        self.absorbing_walls = bool(absorbing_walls)
        low = np.array([-X_MAX, -V_MAX])
        high = np.array([X_MAX, V_MAX])
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self.action_space = spaces.Discrete(3)
        self.state_bounds = (low.copy(), high.copy())
        self.start_state = None if start_state is None else as_state(start_state, low, high, "start_state")
        self.state = np.zeros(2)

    def next_state(self, state: np.ndarray, a: float) -> np.ndarray:
        """One step of the dynamics from (x, v) under action value a."""
        x, v = float(state[0]), float(state[1])
        if self.absorbing_walls and not (-X_MAX < x < X_MAX):
            return np.array([min(max(x, -X_MAX), X_MAX), 0.0])
        x1 = x + v * DT
        v1 = v + (2.0 * a - FRICTION * v) * DT
        v1 = min(max(v1, -V_MAX), V_MAX)  # a no-op in exact arithmetic; guards rounding
        if self.absorbing_walls:
            hit = x1 <= -X_MAX or x1 >= X_MAX  # reaching a wall stops (and then holds) it
        else:
            hit = x1 < -X_MAX or x1 > X_MAX  # strict, so a marble resting at a wall can leave
        if hit:
            x1 = min(max(x1, -X_MAX), X_MAX)
            v1 = 0.0
        return np.array([x1, v1])

    @staticmethod
    def reward(state: np.ndarray, a: float) -> float:
        """R(s, a) = 1 if -1 < x < 1 else 0."""
        return 1.0 if -GOAL_HALF_WIDTH < state[0] < GOAL_HALF_WIDTH else 0.0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        start = option(options, "start_state", self.start_state)
        if start is None:
            self.state = np.array([self.np_random.uniform(-X_MAX, X_MAX), 0.0])
        else:
            self.state = as_state(start, *self.state_bounds, "start_state")
        return self.state.copy(), {}

    def step(self, action):
        j = int(action)
        if not 0 <= j < 3:
            raise ValueError(f"action must be 0, 1 or 2, got {action!r}")
        a = ACTIONS[j]
        r = self.reward(self.state, a)
        self.state = self.next_state(self.state, a)
        return self.state.copy(), r, False, False, {}
