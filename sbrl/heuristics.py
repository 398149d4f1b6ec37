"""The named, swappable steps of minibatch RVM-RL (Algorithm 2, Figure 4.1).

After each minibatch the agent trains a new function approximator and then

- **evaluate / filter** (step 3): keep the new model only if it fits its training data —
  :class:`RMSEFilter` (training RMSE < τ, the dissertation's choice), its scale-free
  reading :class:`RelativeRMSEFilter`, or :class:`AcceptAll`;
- **decide / blend** (step 4): shape the target function approximator with it —
  :class:`UnionBlend` (RV(FA) ← RV(FA) ∪ RV(new), w ← (1 − c) w + c w_new) for RVMs, or
  :class:`Replace` (the target becomes the new model: neural fitted Q);
- **store** (the transfer step): remember the new RVs for the next minibatch —
  :class:`SnapshotStore` accumulates the transitions the RVs came from, so the next RVM
  starts with them as initial bases and as extra training data whose Bellman targets are
  recomputed with the current target; :class:`LatestSnapshot` keeps the latest accepted
  RVM's only; :class:`NoTransfer` keeps nothing.

Each is selected by name in the agent's config (``filter``, ``blend``, ``transfer``).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from sbrl.agents.common import Transitions
from sbrl.fa.target import KernelExpansion


# ----- evaluate / filter ---------------------------------------------------------------
class RMSEFilter:
    """Accept a new model when its training RMSE is below ``threshold`` (τ): "When the
    training RMSE is greater than a preset threshold, we ignore the current RVM" (§4.1),
    read as an absolute threshold in reward units."""

    def __init__(self, threshold: float):
        if not threshold > 0:
            raise ValueError(f"filter threshold must be > 0 (got {threshold})")
        self.threshold = float(threshold)

    def accept(self, rmse: float, targets: np.ndarray) -> bool:
        return bool(np.isfinite(rmse) and rmse < self.threshold)


class RelativeRMSEFilter(RMSEFilter):
    """The scale-free reading of the same filter: accept when RMSE < τ · std(y) of the
    fit's own Bellman targets (τ = 0.5: the fit explains at least 75% of their variance).
    An absolute τ rejects ever more fits as the Q values grow during learning; this one
    judges every fit against the spread of what it had to fit (reading ``tau_relative``)."""

    def accept(self, rmse: float, targets: np.ndarray) -> bool:
        spread = float(np.std(targets))
        return bool(np.isfinite(rmse) and spread > 0 and rmse < self.threshold * spread)


class AcceptAll:
    """Keep every new model (neural fitted Q has no filter)."""

    def accept(self, rmse: float, targets: np.ndarray) -> bool:
        return True


# ----- decide / blend ------------------------------------------------------------------
class UnionBlend:
    """RV(FA) ∪ RV(new), w ← (1 − c) w + c w_new on a :class:`KernelExpansion` target.

    ``discarded``: what "The weights for discarded RVs become zero" (§4.1) does to an RV of
    the FA that the new RVM does not keep. ``"fade"`` (primary): its new weight is zero, so
    the blend gives it (1 − c) w and it fades geometrically — the union grows, as "the
    increment of the RVs can lead to an very large number of them" says. ``"zero"``
    (reading ``discard_zero``): its FA weight is set to zero, so the FA keeps only the new
    RVM's RVs (blended where both have them). With c = 1 the two are the same."""

    def __init__(self, c: float, discarded: str = "fade"):
        if not 0 < c <= 1:
            raise ValueError(f"blend c must be in (0, 1] (got {c})")
        if discarded not in ("fade", "zero"):
            raise ValueError(f"discarded must be 'fade' or 'zero' (got {discarded!r})")
        self.c = float(c)
        self.discarded = discarded

    def initial_target(self, gamma: float, bounds) -> KernelExpansion:
        return KernelExpansion(gamma, bounds)  # RVM_0: no bases, Q ≡ 0

    def apply(self, target: KernelExpansion, new) -> KernelExpansion:
        if self.discarded == "zero":
            target.keep_only(new.relevance_vectors_)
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
    """The snapshot memory: the transitions whose inputs are the stored RVs.

    "Store RV(RVM_{t+1}) for transfer" after each accepted RVM, and "X_transfer are the
    accumulated snapshot samples to be used as an initial bases for next minibatch
    training" (§4.1). ``accumulate=True`` (primary): every store adds the new RVM's RV
    transitions to the memory (a union over all accepted RVMs, each input once);
    ``accumulate=False`` (:class:`LatestSnapshot`, reading ``transfer_latest``): the memory
    is the latest accepted RVM's RVs only."""

    accumulate = True

    def __init__(self):
        self.memory: Optional[Transitions] = None

    def transitions(self) -> Optional[Transitions]:
        return self.memory

    def store(self, relevance_vectors: np.ndarray, inputs: np.ndarray, batch: Transitions) -> None:
        """Keep the rows of ``batch`` whose input (row of ``inputs``) is a relevance vector."""
        rows = {row.tobytes(): i for i, row in enumerate(np.asarray(inputs, dtype=float))}
        index = [rows[rv.tobytes()] for rv in np.asarray(relevance_vectors, dtype=float) if rv.tobytes() in rows]
        new = batch.take(np.array(sorted(set(index)), dtype=int)) if index else None
        if not self.accumulate or self.memory is None:
            self.memory = new
            return
        if new is None:
            return
        # the pool of a fit holds the memory's rows too: add only the inputs not stored yet
        held = {row.tobytes() for row in self._inputs(self.memory)}
        fresh = [i for i, row in enumerate(self._inputs(new)) if row.tobytes() not in held]
        if fresh:
            self.memory = Transitions.concatenate([self.memory, new.take(np.array(fresh, dtype=int))])

    @staticmethod
    def _inputs(t: Transitions) -> np.ndarray:
        """(state, action) rows identifying a stored transition."""
        return np.column_stack([np.asarray(t.states, dtype=float), np.asarray(t.actions, dtype=float)])


class LatestSnapshot(SnapshotStore):
    """The snapshot memory holds the latest accepted RVM's RVs only (reading ``transfer_latest``)."""

    accumulate = False


class NoTransfer:
    def transitions(self) -> Optional[Transitions]:
        return None

    def store(self, relevance_vectors, inputs, batch) -> None:
        pass


FILTERS = {"rmse": RMSEFilter, "rmse_relative": RelativeRMSEFilter, "accept_all": AcceptAll}
BLENDS = {"union": UnionBlend, "replace": Replace}
TRANSFERS = {"accumulated": SnapshotStore, "latest": LatestSnapshot, "none": NoTransfer}
