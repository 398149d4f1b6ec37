"""Action selection: ε-greedy and softmax (Boltzmann) exploration with decay schedules.

The dissertation decays its exploration parameter exponentially: chapter 3 from a start to
an end value over the episodes of a run (ε 1 → 0.01 or 1 → 0.1, softmax temperature
τ 3 → 0.005), chapter 4 by a fixed factor per minibatch down to a floor (ε × 0.9885 per
minibatch, at least 0.1). :class:`ExponentialDecay` covers both: give ``factor`` directly,
or ``steps`` and let the factor be (end/start)^(1/steps).

A policy sees only the Q values of the actions in the current state; agents call
``advance()`` once per decay unit (an episode or a minibatch).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np


@dataclass
class ExponentialDecay:
    """value(t) = max(end, start · factor^t)  (or min(...) when the schedule grows)."""

    start: float
    end: float
    factor: Optional[float] = None
    steps: Optional[int] = None

    def __post_init__(self) -> None:
        if self.start <= 0 or self.end <= 0:
            raise ValueError(f"start and end must be > 0 (got start={self.start}, end={self.end})")
        if self.factor is None:
            if not self.steps or self.steps <= 0:
                raise ValueError("ExponentialDecay needs factor or steps > 0")
            self.factor = (self.end / self.start) ** (1.0 / self.steps)
        if self.factor <= 0:
            raise ValueError(f"factor must be > 0 (got {self.factor})")

    def __call__(self, t: int) -> float:
        value = self.start * self.factor**t
        return max(self.end, value) if self.factor <= 1 else min(self.end, value)


class EpsilonGreedy:
    """With probability ε a uniformly random action, else a greedy one (ties broken at random)."""

    def __init__(self, start: float = 1.0, end: float = 0.1, factor: Optional[float] = None,
                 steps: Optional[int] = None):
        if not (0 < start <= 1 and 0 < end <= 1):
            raise ValueError(f"epsilon start and end must be in (0, 1] (got {start}, {end})")
        self.schedule = ExponentialDecay(start, end, factor, steps)
        self.t = 0

    @property
    def epsilon(self) -> float:
        return self.schedule(self.t)

    def advance(self) -> None:
        self.t += 1

    def probabilities(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        greedy = q == q.max()
        return self.epsilon / len(q) + (1 - self.epsilon) * greedy / greedy.sum()

    def select(self, q: np.ndarray, rng: np.random.Generator) -> int:
        q = np.asarray(q, dtype=float)
        if rng.random() < self.epsilon:
            return int(rng.integers(len(q)))
        return greedy(q, rng)

    def choose(self, q_of_state: Callable[[], np.ndarray], n_actions: int, rng: np.random.Generator) -> int:
        """Like :meth:`select`, but computes the Q values only when it exploits."""
        if rng.random() < self.epsilon:
            return int(rng.integers(n_actions))
        return greedy(q_of_state(), rng)


class Softmax:
    """Boltzmann exploration: P(a) ∝ exp(Q(s, a) / τ), τ decaying."""

    def __init__(self, start: float = 3.0, end: float = 0.005, factor: Optional[float] = None,
                 steps: Optional[int] = None):
        self.schedule = ExponentialDecay(start, end, factor, steps)
        self.t = 0

    @property
    def temperature(self) -> float:
        return self.schedule(self.t)

    def advance(self) -> None:
        self.t += 1

    def probabilities(self, q: np.ndarray) -> np.ndarray:
        z = (np.asarray(q, dtype=float) - np.max(q)) / self.temperature  # shift: no overflow
        p = np.exp(z)
        return p / p.sum()

    def select(self, q: np.ndarray, rng: np.random.Generator) -> int:
        return int(rng.choice(len(q), p=self.probabilities(q)))

    def choose(self, q_of_state: Callable[[], np.ndarray], n_actions: int, rng: np.random.Generator) -> int:
        return self.select(q_of_state(), rng)


def greedy(q: np.ndarray, rng: Optional[np.random.Generator] = None) -> int:
    """argmax_a Q(s, a); ties broken uniformly at random when ``rng`` is given, else first."""
    q = np.asarray(q, dtype=float)
    best = np.flatnonzero(q == q.max())
    if rng is None or len(best) == 1:
        return int(best[0])
    return int(rng.choice(best))
