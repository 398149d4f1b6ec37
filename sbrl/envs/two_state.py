"""The two-state toy problem of chapter 3 (``sbrl/TwoState-v0``)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sbrl.envs._common import option


class TwoStateEnv(gym.Env):
    """The deterministic two-state problem of Lee (2017), section 3.3 (Figure 3.2).

    Spaces
        observation ``Discrete(2)``: the state s in {0, 1} itself.
        action ``Discrete(2)``: the index is the dissertation's action a in {0, 1}
        (0 = stay, 1 = switch).

    Dynamics (deterministic)::

        s' = s          if a = 0
        s' = 1 - s      if a = 1

    Reward ``R(s, a) = 0 if s == a else 1``, a function of the state *before* the step and the
    action, exactly as the dissertation writes it.  The optimal policy (a = 1 in state 0, a = 0
    in state 1) earns 1 on every step.

    Termination: never (non-episodic).  Truncation: through ``max_episode_steps``; the id is
    registered with 500 steps (the dissertation gives no length for this task; 500 is the
    length of the other two chapter-3 tasks).

    Start state: uniform over {0, 1}; ``reset(options={"start_state": s})`` sets it.

    Attributes
        ``state_bounds`` = (array([0.]), array([1.])): the range of the observation, for input
        normalisation (every sbrl env has this attribute).
        ``n_states`` = 2, ``actions`` = (0, 1) (index -> dissertation action value).

    ``transition_table()`` returns the full (next state, reward) tables.
    """

    metadata = {"render_modes": [], "render_fps": 4}

    n_states = 2
    actions = (0, 1)

    def __init__(self, render_mode: str | None = None) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode must be None for TwoState, got {render_mode!r}")
        self.render_mode = None
        self.observation_space = spaces.Discrete(2)
        self.action_space = spaces.Discrete(2)
        self.state_bounds = (np.array([0.0]), np.array([1.0]))
        self.state = 0

    @staticmethod
    def next_state(s: int, a: int) -> int:
        """The transition function s' = s if a == 0 else 1 - s."""
        return s if a == 0 else 1 - s

    @staticmethod
    def reward(s: int, a: int) -> float:
        """The reward function R(s, a) = 0 if s == a else 1."""
        return 0.0 if s == a else 1.0

    def transition_table(self) -> tuple[np.ndarray, np.ndarray]:
        """(next_state[s, a], reward[s, a]) for every state and action index."""
        nxt = np.array([[self.next_state(s, a) for a in self.actions] for s in range(2)])
        rew = np.array([[self.reward(s, a) for a in self.actions] for s in range(2)])
        return nxt, rew

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        start = option(options, "start_state")
        if start is None:
            self.state = int(self.np_random.integers(2))
        else:
            if start not in (0, 1):
                raise ValueError(f"start_state must be 0 or 1, got {start!r}")
            self.state = int(start)
        return self.state, {}

    def step(self, action):
        a = int(action)
        if a not in (0, 1):
            raise ValueError(f"action must be 0 or 1, got {action!r}")
        r = self.reward(self.state, a)
        self.state = self.next_state(self.state, a)
        return self.state, r, False, False, {}
