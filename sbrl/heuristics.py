"""The named, swappable steps of minibatch RVM-RL (Algorithm 2, Figure 4.1).

After each minibatch the agent trains a new function approximator and then

- **evaluate / filter** (step 3): keep the new model only if it fits its training data —
  :class:`RMSEFilter` (training RMSE < τ, the dissertation's choice) or :class:`AcceptAll`;
- **decide / blend** (step 4): shape the target function approximator with it —
  :class:`UnionBlend` (RV(FA) ← RV(FA) ∪ RV(new), w ← (1 − c) w + c w_new) for RVMs, or
  :class:`Replace` (the target becomes the new model: neural fitted Q);
- **store** (the transfer step): remember the new RVs for the next minibatch —
  :class:`SnapshotStore` keeps the transitions the RVs came from, so the next RVM starts
  with them as initial bases and as extra training data whose Bellman targets are
  recomputed with the current target; :class:`NoTransfer` keeps nothing.

Each is selected by name in the agent's config (``filter``, ``blend``, ``transfer``).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from sbrl.agents.common import Transitions
from sbrl.fa.target import KernelExpansion


# ----- evaluate / filter ---------------------------------------------------------------
class RMSEFilter:
    """Accept a new model when its training RMSE is below ``threshold`` (τ)."""

    def __init__(self, threshold: float):
        if not threshold > 0:
            raise ValueError(f"filter threshold must be > 0 (got {threshold})")
        self.threshold = float(threshold)

    def accept(self, rmse: float) -> bool:
        return bool(np.isfinite(rmse) and rmse < self.threshold)


class AcceptAll:
    """Keep every new model (neural fitted Q has no filter)."""

    def accept(self, rmse: float) -> bool:
        return True


# ----- decide / blend ------------------------------------------------------------------
class UnionBlend:
    """RV(FA) ∪ RV(new), w ← (1 − c) w + c w_new on a :class:`KernelExpansion` target."""

    def __init__(self, c: float):
        if not 0 < c <= 1:
            raise ValueError(f"blend c must be in (0, 1] (got {c})")
        self.c = float(c)

    def initial_target(self, gamma: float, bounds) -> KernelExpansion:
        return KernelExpansion(gamma, bounds)  # RVM_0: no bases, Q ≡ 0

    def apply(self, target: KernelExpansion, new) -> KernelExpansion:
        target.union_blend(new.relevance_vectors_, new.coef_, self.c, float(getattr(new, "intercept_", 0.0)))
        return target


class Replace:
    """The new model becomes the target (neural fitted Q: the network is trained in place)."""

    def initial_target(self, gamma: float, bounds):
        return None  # the agent acts with its (untrained) model until the first fit

    def apply(self, target, new):
        return new


# ----- store / transfer ----------------------------------------------------------------
class SnapshotStore:
    """The snapshot memory: the transitions whose inputs are the stored RVs."""

    def __init__(self):
        self.memory: Optional[Transitions] = None

    def transitions(self) -> Optional[Transitions]:
        return self.memory

    def store(self, relevance_vectors: np.ndarray, inputs: np.ndarray, batch: Transitions) -> None:
        """Keep the rows of ``batch`` whose input (row of ``inputs``) is a relevance vector."""
        rows = {row.tobytes(): i for i, row in enumerate(np.asarray(inputs, dtype=float))}
        index = [rows[rv.tobytes()] for rv in np.asarray(relevance_vectors, dtype=float) if rv.tobytes() in rows]
        self.memory = batch.take(np.array(sorted(set(index)), dtype=int)) if index else None


class NoTransfer:
    def transitions(self) -> Optional[Transitions]:
        return None

    def store(self, relevance_vectors, inputs, batch) -> None:
        pass


FILTERS = {"rmse": RMSEFilter, "accept_all": AcceptAll}
BLENDS = {"union": UnionBlend, "replace": Replace}
TRANSFERS = {"snapshot": SnapshotStore, "none": NoTransfer}
