"""gymnasium's Box2D tasks of section 6.3.3 as sbrl envs (``sbrl/LunarLander-v3``, ``sbrl/CarRacing-v3``).

The dissertation ran fRVM-RL on OpenAI Gym's ``LunarLander-v2`` and ``CarRacing-v0``; these
are gymnasium's current ``LunarLander-v3`` and ``CarRacing-v3`` with discrete actions, as
subclasses (not wrappers: the agents step ``env.unwrapped``) that add what sbrl's agents
read from an env (the conventions of :mod:`sbrl.envs`):

* ``state_bounds``: the finite bounds of the observation space (:class:`FiniteBounds`) —
  the normalisation bounds of the RVMs' kernel;
* ``seeded_starts = True``: these envs cannot be reset into a given state, so the greedy
  evaluation's start "states" are reset seeds (:func:`sbrl.agents.common.fixed_start_states`,
  :func:`sbrl.agents.common.greedy_evaluation`); random practice (a settable ``state``) is
  impossible too: their practice is ``dynamics`` (random-action episodes).

Action values are the action indices (no ``actions`` attribute: the fallback of
:func:`sbrl.agents.common.action_values`). Dynamics, rewards and termination are gymnasium's.
Box2D is an optional extra (``pip install -e .[box2d]``): this module imports it only when
one of these envs is made.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.envs.box2d.car_racing import CarRacing
from gymnasium.envs.box2d.lunar_lander import LunarLander

__all__ = ["FiniteBounds", "LunarLanderEnv", "CarRacingPixelsEnv", "pixel_features", "CRASH_REWARD"]

#: LunarLander's reward on the step that ends an episode by crashing (or flying off screen).
CRASH_REWARD = -100.0


class FiniteBounds:
    """Mixin: ``state_bounds`` from the (finite) Box observation space, and seeded starts."""

    seeded_starts = True

    @property
    def state_bounds(self):
        space = self.observation_space
        low, high = np.asarray(space.low, dtype=float), np.asarray(space.high, dtype=float)
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise ValueError(f"{type(self).__name__}'s observation space is not finite: no state bounds")
        return low, high


class LunarLanderEnv(FiniteBounds, LunarLander):
    """gymnasium's ``LunarLander-v3`` (discrete: 4 actions — none, left engine, main engine,
    right engine), unchanged, with ``state_bounds`` = its observation box: x, y ∈ [−2.5, 2.5],
    ẋ, ẏ ∈ [−10, 10], angle ∈ [−2π, 2π], angular velocity ∈ [−10, 10], leg contacts ∈ [0, 1].
    An episode ends (terminates) by crashing or leaving the screen (reward −100,
    :data:`CRASH_REWARD`) or by coming to rest (+100); registered limit 1000 steps. "Solved"
    is a return of 200."""

    def __init__(self, continuous: bool = False, **kwargs):
        if continuous:
            raise ValueError("sbrl's LunarLander has discrete actions (continuous=False)")
        super().__init__(continuous=False, **kwargs)


def pixel_features(frame: np.ndarray, block: int = 8) -> np.ndarray:
    """A (96, 96, 3) uint8 frame as (96/block)² features in [0, 1]: the grey level
    (R + G + B) / 3 / 255 averaged over each block × block square, row-major (block 8: 144)."""
    frame = np.asarray(frame, dtype=float)
    h, w = frame.shape[:2]
    if h % block or w % block:
        raise ValueError(f"block {block} does not divide the frame's {h} × {w}")
    grey = frame.mean(axis=2) / 255.0
    return grey.reshape(h // block, block, w // block, block).mean(axis=(1, 3)).ravel()


class CarRacingPixelsEnv(FiniteBounds, CarRacing):
    """gymnasium's ``CarRacing-v3`` with discrete actions (5: none, steer right, steer left,
    gas, brake) whose observation is its 96 × 96 RGB frame made small enough for a kernel:
    grey level, averaged over ``block`` × ``block`` squares (default 8: a 12 × 12 image,
    144 features, row-major from the top-left; the bottom 1.5 rows are the speed/steering
    indicator bar), scaled to [0, 1] (:func:`pixel_features`). Observation space
    ``Box(0, 1, (144,), float64)``, so ``state_bounds`` are [0, 1] per feature. Rewards,
    tracks (drawn from the reset seed) and termination (lap complete, or off the playfield
    with −100) are gymnasium's; registered limit 1000 steps."""

    def __init__(self, continuous: bool = False, block: int = 8, **kwargs):
        if continuous:
            raise ValueError("sbrl's CarRacing has discrete actions (continuous=False)")
        super().__init__(continuous=False, **kwargs)
        if 96 % int(block):
            raise ValueError(f"block must divide 96 (got {block})")
        self.block = int(block)
        n = (96 // self.block) ** 2
        self.observation_space = spaces.Box(0.0, 1.0, (n,), dtype=np.float64)

    def step(self, action):
        # gymnasium's reset ends with self.step(None): its observation comes through here too
        frame, reward, terminated, truncated, info = super().step(action)
        return pixel_features(frame, self.block), reward, terminated, truncated, info
