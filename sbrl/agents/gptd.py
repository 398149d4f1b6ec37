"""The online GPTD agent (Engel, Mannor & Meir 2003/2005): GPSARSA on state-action inputs.

At every step, in s_t with action a_t chosen, the agent observes r_t and s_{t+1}, chooses
a_{t+1} by its exploration policy on Q(s_{t+1}, ·) = the GPTD posterior mean, and updates the
GP with the transition (x_t, r_t, x_{t+1}), x = (s, a) — or with a terminal transition
(value after termination 0) when s_{t+1} ends the episode. The sparse GP itself is
:class:`sbrl.fa.gptd.GPTD`.

Used as a baseline in chapter 3 (the marble, episodes of 500 steps) and chapter 4 (mountain
car, pole balancing), where it runs in chunks of as many steps as a minibatch so that every
arm is evaluated after the same number of samples. Each chunk starts from a fresh reset,
like a minibatch of the fitted-Q agents; the goal restarts the env within a chunk.
"""

from __future__ import annotations

import logging
import time
from typing import Callable, Dict

import numpy as np

from sbrl.agents.common import StateActionInputs, as_state, greedy_evaluation, make_env
from sbrl.agents.fitted_q import Timers

log = logging.getLogger(__name__)


class GPTDAgent:
    def __init__(self, env_cfg, gptd, exploration, rng: np.random.Generator, env_seed: int):
        self.env_cfg = env_cfg
        self.env = make_env(env_cfg).unwrapped
        self.inputs = StateActionInputs(self.env)
        self.n_actions = self.inputs.n_actions
        self.gptd = gptd
        self.exploration = exploration
        self.rng = rng
        self.env_seed = env_seed
        self._first_reset = True
        self.timers = Timers()

    @classmethod
    def from_config(cls, cfg, gptd) -> "GPTDAgent":
        from hydra.utils import instantiate

        from sbrl.seeding import child_seed, rng

        return cls(cfg.env, gptd, instantiate(cfg.exploration), rng(cfg.seed, "exploration"),
                   child_seed(cfg.seed, "env"))

    def q_values(self, states: np.ndarray) -> np.ndarray:
        states = np.atleast_2d(states)
        return np.asarray(self.gptd.predict(self.inputs.all_actions(states))).reshape(len(states), self.n_actions)

    def _choose(self, state: np.ndarray) -> int:
        return self.exploration.choose(lambda: self.q_values(state)[0], self.n_actions, self.rng)

    def collect(self, n_steps: int) -> Dict[str, float]:
        """``n_steps`` steps of GPSARSA from a fresh reset (restarting at the goal)."""
        env, clock = self.env, time.perf_counter
        seed = self.env_seed if self._first_reset else None
        self._first_reset = False
        s = as_state(env.reset(seed=seed)[0])
        self.gptd.start_episode()
        t0 = clock()
        a = self._choose(s)
        self.timers.action_selection += clock() - t0
        rewards, goals = 0.0, 0
        timers = self.timers
        for _ in range(n_steps):
            t0 = clock()
            obs, r, terminated, _, _ = env.step(a)
            t1 = clock()
            s2 = as_state(obs)
            x = self.inputs.pairs(s[None], [a])[0]
            if terminated:  # the value after the goal is 0: a terminal GPTD transition
                self.gptd.update(x, r, terminal=True)
                s = as_state(env.reset()[0])
                t2 = clock()
                a = self._choose(s)
                goals += 1
            else:
                a2 = self._choose(s2)  # SARSA: the next action, on the current posterior
                t2 = clock()
                self.gptd.update(x, r, self.inputs.pairs(s2[None], [a2])[0])
                s, a = s2, a2
            t3 = clock()
            timers.env_step += t1 - t0
            if terminated:
                timers.fit += t2 - t1
                timers.action_selection += t3 - t2
            else:
                timers.action_selection += t2 - t1
                timers.fit += t3 - t2
            rewards += r
        self.timers.n_env_steps += n_steps
        return {"collected_reward": rewards / n_steps, "goals_reached": float(goals),
                "n_rv": float(self.gptd.n_bases_), "epsilon": float(getattr(self.exploration, "epsilon", np.nan))}

    @property
    def model(self):
        """The GP: what the agent acts with (``sbrl.fa.load_npz`` reloads its snapshot)."""
        return self.gptd


def run_online(agent: GPTDAgent, n_chunks: int, chunk: int, start_states, max_steps: int,
               log_metrics: Callable[[int, Dict[str, float]], None], metric: str, progress=None) -> None:
    """Learn online for ``n_chunks`` × ``chunk`` steps, evaluating greedily after each chunk
    (step = chunk index, as a minibatch index; step 0 is the untrained agent)."""
    key = {"steps": "steps", "mean_reward": "mean_reward", "return": "returns"}[metric]
    first = greedy_evaluation(agent.env_cfg, agent.q_values, start_states, max_steps)
    log_metrics(0, {metric: float(np.mean(first[key]))})
    for m in range(1, n_chunks + 1):
        metrics = agent.collect(chunk)
        agent.exploration.advance()
        t0 = time.perf_counter()
        result = greedy_evaluation(agent.env_cfg, agent.q_values, start_states, max_steps)
        agent.timers.evaluation += time.perf_counter() - t0
        metrics[metric] = float(np.mean(result[key]))
        log_metrics(m, metrics)
        log.info("chunk %d/%d: %s %.3f, %d bases, eps %.3f", m, n_chunks, metric, metrics[metric],
                 metrics["n_rv"], metrics["epsilon"])
        if progress is not None:
            progress.update(1)
    log_metrics(n_chunks, agent.timers.as_metrics())
