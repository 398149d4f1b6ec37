"""The dissertation's environments as gymnasium environments, registered on import.

===========================  =======================================================  =========================  =========
id                           class                                                    spaces (obs / action)      max steps
===========================  =======================================================  =========================  =========
``sbrl/TwoState-v0``         :class:`~sbrl.envs.two_state.TwoStateEnv`                Discrete(2) / Discrete(2)  500
``sbrl/Chain-v0``            :class:`~sbrl.envs.chain.ChainEnv`                       Discrete(n) / Discrete(3)  500
``sbrl/Marble-v0``           :class:`~sbrl.envs.marble.MarbleEnv`                     Box(2) / Discrete(3)       500
``sbrl/MountainCar-v0``      :class:`~sbrl.envs.mountain_car.MountainCarEnv`          Box(2) / Discrete(3)       1000
``sbrl/PoleBalancing-v0``    :class:`~sbrl.envs.pole_balancing.PoleBalancingEnv`      Box(4) / Discrete(3)       1000
``sbrl/OctopusArm-v0``       :class:`~sbrl.envs.octopus_arm.OctopusArmEnv`            Box(88 or 90) / Box(30)    1000
``sbrl/ContinuousChain-v0``  :class:`~sbrl.envs.continuous_chain.ContinuousChainEnv`  Box(1) / Box(1)            50
``sbrl/LunarLander-v3``      :class:`~sbrl.envs.box2d.LunarLanderEnv`                 Box(8) / Discrete(4)       1000
``sbrl/CarRacing-v3``        :class:`~sbrl.envs.box2d.CarRacingPixelsEnv`             Box(144) / Discrete(5)     1000
===========================  =======================================================  =========================  =========

``sbrl/ContinuousChain-v0`` is not in the text: Figure 5.2 shows a multimodal Q on a problem
the dissertation does not describe, and this chain with one real-valued jump is sbrl's.

Conventions shared by every env (each class docstring is that env's full specification):

* Discrete actions are indices; the class attribute ``actions`` (``forces`` for the pole)
  maps an index to the dissertation's action value.
* ``env.unwrapped.state_bounds = (low, high)``: finite float64 bounds of the observation for
  input normalisation (the RVM's normalised RBF kernel).  They equal ``observation_space``'s
  bounds where those are finite and are documented "normalisation bounds" elsewhere.
* Observations are float64 (Box) or ``int`` (Discrete); Box actions are float64.
* Non-episodic tasks never terminate and end by truncation (``max_episode_steps``); goal
  arrivals terminate.  ``reset(options={"start_state": ...})`` sets the start state of the
  envs that have one to choose (the octopus arm takes ``options={"goal": (x, y)}``).
  An env that cannot be put into a given state says so with ``seeded_starts = True``: its
  evaluation start "states" are reset seeds (:func:`sbrl.agents.common.greedy_evaluation`).
* ``render_mode="rgb_array"`` (mountain car, pole balancing, octopus arm) returns an
  (H, W, 3) uint8 frame drawn with numpy; nothing needs a screen.

The Box2D tasks of chapter 6 (section 6.3.3) are gymnasium's ``LunarLander-v3`` and
``CarRacing-v3`` with discrete actions, as the subclasses of :mod:`sbrl.envs.box2d` that add
``state_bounds`` and ``seeded_starts`` (CarRacing's observation also made 144 grey-level
block averages in [0, 1]); they need the ``box2d`` extra, imported only when one is made.
"""

from __future__ import annotations

import gymnasium as gym

from sbrl.envs.chain import ChainEnv
from sbrl.envs.continuous_chain import ContinuousChainEnv
from sbrl.envs.marble import MarbleEnv
from sbrl.envs.mountain_car import MountainCarEnv
from sbrl.envs.octopus_arm import OctopusArmEnv
from sbrl.envs.pole_balancing import PoleBalancingEnv
from sbrl.envs.two_state import TwoStateEnv

__all__ = [
    "BOX2D_IDS",
    "ENV_IDS",
    "ChainEnv",
    "ContinuousChainEnv",
    "MarbleEnv",
    "MountainCarEnv",
    "OctopusArmEnv",
    "PoleBalancingEnv",
    "TwoStateEnv",
    "register_envs",
]

#: id -> (entry point, max_episode_steps)
_REGISTRY = {
    "sbrl/TwoState-v0": ("sbrl.envs.two_state:TwoStateEnv", 500),
    "sbrl/Chain-v0": ("sbrl.envs.chain:ChainEnv", 500),
    "sbrl/Marble-v0": ("sbrl.envs.marble:MarbleEnv", 500),
    "sbrl/MountainCar-v0": ("sbrl.envs.mountain_car:MountainCarEnv", 1000),
    "sbrl/PoleBalancing-v0": ("sbrl.envs.pole_balancing:PoleBalancingEnv", 1000),
    "sbrl/OctopusArm-v0": ("sbrl.envs.octopus_arm:OctopusArmEnv", 1000),
    "sbrl/ContinuousChain-v0": ("sbrl.envs.continuous_chain:ContinuousChainEnv", 50),
}
#: gymnasium's Box2D tasks (section 6.3.3; the ``box2d`` extra), not the dissertation's own envs
_BOX2D_REGISTRY = {
    "sbrl/LunarLander-v3": ("sbrl.envs.box2d:LunarLanderEnv", 1000),
    "sbrl/CarRacing-v3": ("sbrl.envs.box2d:CarRacingPixelsEnv", 1000),
}

ENV_IDS = tuple(_REGISTRY)
BOX2D_IDS = tuple(_BOX2D_REGISTRY)


def register_envs() -> None:
    """Register every sbrl id with gymnasium (idempotent; run on import)."""
    for env_id, (entry_point, max_steps) in {**_REGISTRY, **_BOX2D_REGISTRY}.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point, max_episode_steps=max_steps)


register_envs()
