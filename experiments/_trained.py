"""What the figures that analyse trained agents share (fig-4.4, 4.7, 4.8, 4.9).

Such a figure trains nothing: its job loads the final target FA of the same (arm, seed,
profile, reading) from the figure that trained it (``source`` in its config, e.g. ``fig-4.3``) and
evaluates it — a greedy trajectory, Q on a grid — logging what its report plots. The source
run is that of today's config (:func:`sbrl.report.selection.source_run`), never one of other
settings or of a study.
"""

from __future__ import annotations

import numpy as np
from omegaconf import DictConfig

from sbrl import tracking
from sbrl.agents.common import StateActionInputs, make_env
from sbrl.report.selection import source_run


def trained_agent(cfg: DictConfig):
    """(model, inputs, q_values) of the source figure's run for this job's arm and seed;
    ``q_values(states)`` → (n, A). Raises LookupError if that run does not exist."""
    source = source_run(cfg)
    model = tracking.download_model(source.info.run_id, "target")
    env = make_env(cfg.env)
    inputs = StateActionInputs(env)
    env.close()

    def q_values(states: np.ndarray) -> np.ndarray:
        states = np.atleast_2d(states)
        return np.asarray(model.predict(inputs.all_actions(states))).reshape(len(states), inputs.n_actions)

    return model, inputs, q_values, source.info.run_id


def greedy_actions(q_values, states: np.ndarray) -> np.ndarray:
    """The greedy action index in each state (the policy the trajectory followed)."""
    return np.asarray(q_values(states)).argmax(axis=1)
