"""The (2b+1)-state chain of chapter 3 (``sbrl/Chain-v0``)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sbrl.envs._common import option

#: Action index -> the dissertation's action value.
ACTIONS = (-1, 0, 1)


class ChainEnv(gym.Env):
    """The discrete chain of Lee (2017), section 3.3 (Figure 3.3).

    States s in {-b, ..., b} (``n_states = 2b + 1``), actions a in {-1, 0, +1}.

    Spaces
        observation ``Discrete(n_states)``: index ``k = s + b`` (so k = 0 is s = -b and
        k = b is the middle state s = 0).
        action ``Discrete(3)``: index 0, 1, 2 -> a = -1, 0, +1 (``ACTIONS``).

    Dynamics (deterministic), as the dissertation's equation::

        s' = s + a      if -b < s < b
        s' = s          otherwise

    so with ``absorbing_ends=True`` (default) the two end states -b and b keep the chain
    there for the rest of the episode, exactly as written.  ``absorbing_ends=False`` gives the
    common variant ``s' = clip(s + a, -b, b)`` (the ends can be left); that is *not* the
    dissertation's equation.

    Reward ``R(s, a) = 1 if -b/10 < s < b/10 else 0``, on the state *before* the step (the
    dissertation's R(s, a)).  For b < 10 only s = 0 is rewarded.

    Termination: never (non-episodic: "it needs to maintain in the goal region until the
    simulation time (500 steps) ends").  Truncation: registered ``max_episode_steps=500``.

    Start state: uniform over all 2b + 1 states (the dissertation starts runs in unexplored
    regions, but does not give the distribution); ``reset(options={"start_state": s})`` with s
    in -b..b (the state value, not the index) sets it.

    Arguments
        ``n_states``: odd integer >= 3 (default 21, b = 10).  Figure 3.3 speaks of sizes
        10 to 100; a size must be given here as an odd number of states (e.g. 41 for b = 20).
        ``absorbing_ends``: see above.

    Attributes
        ``b`` (half size), ``n_states``, ``actions`` = (-1, 0, 1),
        ``state_bounds`` = (array([0.]), array([n_states - 1.])) in observation (index) units.
    """

    metadata = {"render_modes": [], "render_fps": 4}

    actions = ACTIONS

    def __init__(
        self,
        n_states: int = 21,
        absorbing_ends: bool = True,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode must be None for Chain, got {render_mode!r}")
        if isinstance(n_states, bool) or not isinstance(n_states, (int, np.integer)):
            raise ValueError(f"n_states must be an odd integer >= 3, got {n_states!r}")
        if n_states < 3 or n_states % 2 == 0:
            raise ValueError(f"n_states must be an odd integer >= 3 (2b + 1), got {n_states!r}")
        self.render_mode = None
        self.n_states = int(n_states)
        self.b = (self.n_states - 1) // 2
        self.absorbing_ends = bool(absorbing_ends)
        self.observation_space = spaces.Discrete(self.n_states)
        self.action_space = spaces.Discrete(3)
        self.state_bounds = (np.array([0.0]), np.array([float(self.n_states - 1)]))
        self.s = 0  # the dissertation's state value in -b..b

    # the model -------------------------------------------------------------------------------
    def next_state(self, s: int, a: int) -> int:
        """The transition function on state values (not indices)."""
        b = self.b
        if self.absorbing_ends:
            return s + a if -b < s < b else s
        return min(max(s + a, -b), b)

    def reward(self, s: int, a: int) -> float:
        """R(s, a) = 1 if -b/10 < s < b/10 else 0."""
        b = self.b
        return 1.0 if -b / 10.0 < s < b / 10.0 else 0.0

    def transition_table(self) -> tuple[np.ndarray, np.ndarray]:
        """(next_index[k, j], reward[k, j]) for observation index k and action index j."""
        nxt = np.empty((self.n_states, 3), dtype=np.int64)
        rew = np.empty((self.n_states, 3), dtype=np.float64)
        for k in range(self.n_states):
            s = k - self.b
            for j, a in enumerate(ACTIONS):
                nxt[k, j] = self.next_state(s, a) + self.b
                rew[k, j] = self.reward(s, a)
        return nxt, rew

    # gymnasium API ---------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        start = option(options, "start_state")
        if start is None:
            self.s = int(self.np_random.integers(self.n_states)) - self.b
        else:
            if isinstance(start, bool) or not isinstance(start, (int, np.integer)) or not (
                -self.b <= start <= self.b
            ):
                raise ValueError(f"start_state must be an integer in [{-self.b}, {self.b}], got {start!r}")
            self.s = int(start)
        return self.s + self.b, {}

    def step(self, action):
        j = int(action)
        if not 0 <= j < 3:
            raise ValueError(f"action must be 0, 1 or 2, got {action!r}")
        a = ACTIONS[j]
        r = self.reward(self.s, a)
        self.s = self.next_state(self.s, a)
        return self.s + self.b, r, False, False, {}
