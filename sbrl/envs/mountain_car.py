"""Mountain car as used in chapters 4 and 6 (``sbrl/MountainCar-v0``)."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sbrl.envs._common import as_state, option
from sbrl.envs._render import Canvas

#: Action index -> the dissertation's action value a (backward, none, forward).
ACTIONS = (-1.0, 0.0, 1.0)
#: Engine force per unit action (Sutton & Barto's mountain car; gymnasium's ``force``).
FORCE = 0.001
#: Gravity term coefficient: v += -GRAVITY cos(3x) (gymnasium's ``gravity``).
GRAVITY = 0.0025
X_MIN, X_MAX = -1.2, 0.6
V_MAX = 0.07
#: The goal at the top of the right hill (section 4.2.1: "x_t >= 0.5").
GOAL_X = 0.5


def hill_height(x):
    """Height of the track used for drawing, y = 0.45 sin(3x) + 0.55 (gymnasium's)."""
    return 0.45 * np.sin(3.0 * np.asarray(x)) + 0.55


class MountainCarEnv(gym.Env):
    """The mountain car of Lee (2017), sections 4.2.1 and 6.3.1 (Figures 4.2-4.4, 6.3).

    Spaces
        observation ``Box([-1.2, -0.07], [0.6, 0.07], float64)``: (x, v).
        action ``Discrete(3)``: index 0, 1, 2 -> a = -1 (backward), 0 (none), +1 (forward).

    Dynamics: the classic ones, identical to gymnasium's ``MountainCar-v0``::

        v' = clip(v + 0.001 a - 0.0025 cos(3x), -0.07, 0.07)
        x' = clip(x + v', -1.2, 0.6)
        v' = 0 if x' == -1.2 and v' < 0          (inelastic left wall)

    Reward ``-1`` per step, ``0`` on the step that reaches the goal (x' >= 0.5), as in the
    dissertation's r_t.

    Termination: x' >= 0.5 (gymnasium's version also asks v' >= 0, which always holds when
    the goal is reached from the left).  Truncation: registered ``max_episode_steps=1000``,
    a sensible cap for evaluating "steps to reach the goal" (Figures 4.3, 6.3); training
    collects 1000-sample minibatches across restarts, so an agent simply calls ``reset()``
    after each termination.

    Start state, the difference from gymnasium (which starts at x ~ U(-0.6, -0.4), v = 0):
    the dissertation "restarts from a random position" after every goal; here ``reset()``
    draws x ~ U[-1.2, 0.5) and v ~ U[-0.07, 0.07] (the whole non-goal state space).
    ``reset(options={"start_state": (x, v)})`` or the ``start_state`` kwarg fixes it;
    Figure 4.4's greedy trajectory starts at (-0.3, 0).

    Rendering: ``render_mode="rgb_array"`` draws the hill, the goal flag and the car
    (400 x 300 px).

    Attributes
        ``state_bounds`` = (array([-1.2, -0.07]), array([0.6, 0.07])) (the observation box),
        ``actions`` = (-1.0, 0.0, 1.0).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    actions = ACTIONS

    def __init__(
        self,
        start_state: tuple[float, float] | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        low = np.array([X_MIN, -V_MAX])
        high = np.array([X_MAX, V_MAX])
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self.action_space = spaces.Discrete(3)
        self.state_bounds = (low.copy(), high.copy())
        self.start_state = None if start_state is None else as_state(start_state, low, high, "start_state")
        self.state = np.array([-0.5, 0.0])
        self._last_action = 1

    @staticmethod
    def next_state(state: np.ndarray, a: float) -> np.ndarray:
        """One step of the classic dynamics from (x, v) under action value a."""
        x, v = float(state[0]), float(state[1])
        v = v + FORCE * a - GRAVITY * math.cos(3.0 * x)
        v = min(max(v, -V_MAX), V_MAX)
        x = min(max(x + v, X_MIN), X_MAX)
        if x == X_MIN and v < 0.0:
            v = 0.0
        return np.array([x, v])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        start = option(options, "start_state", self.start_state)
        if start is None:
            self.state = np.array(
                [self.np_random.uniform(X_MIN, GOAL_X), self.np_random.uniform(-V_MAX, V_MAX)]
            )
        else:
            self.state = as_state(start, *self.state_bounds, "start_state")
        self._last_action = 1
        return self.state.copy(), {}

    def step(self, action):
        j = int(action)
        if not 0 <= j < 3:
            raise ValueError(f"action must be 0, 1 or 2, got {action!r}")
        self._last_action = j
        self.state = self.next_state(self.state, ACTIONS[j])
        terminated = bool(self.state[0] >= GOAL_X)
        reward = 0.0 if terminated else -1.0
        return self.state.copy(), reward, terminated, False, {}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        cv = Canvas(400, 300, (X_MIN - 0.05, X_MAX + 0.05), (-0.2, 1.3), background=(235, 242, 250))
        xs = np.linspace(X_MIN, X_MAX, 200)
        ground = [(X_MIN - 0.05, -0.2)] + list(zip(xs, hill_height(xs))) + [(X_MAX + 0.05, -0.2)]
        cv.fill_polygon(ground, (170, 200, 150))
        cv.polyline(list(zip(xs, hill_height(xs))), (60, 90, 50), 2.0)
        fy = float(hill_height(GOAL_X))
        cv.line((GOAL_X, fy), (GOAL_X, fy + 0.2), (40, 40, 40), 2.0)
        cv.fill_polygon([(GOAL_X, fy + 0.2), (GOAL_X + 0.08, fy + 0.17), (GOAL_X, fy + 0.14)], (230, 190, 0))
        x = float(self.state[0])
        ang = math.atan(1.35 * math.cos(3.0 * x))  # slope of the drawn hill (0.45 * 3)
        c, s = math.cos(ang), math.sin(ang)
        base = np.array([x, float(hill_height(x))])
        along, up = np.array([c, s]), np.array([-s, c])
        half_len, height, clearance = 0.07, 0.06, 0.02
        body = [base + along * dx + up * (clearance + dy) for dx, dy in
                ((-half_len, 0.0), (half_len, 0.0), (half_len, height), (-half_len, height))]
        color = {0: (200, 60, 60), 1: (90, 90, 90), 2: (60, 110, 200)}[self._last_action]
        cv.fill_polygon(body, color)
        for dx in (-0.045, 0.045):
            cv.disc(base + along * dx + up * clearance, 4.0, (30, 30, 30))
        return cv.frame()
