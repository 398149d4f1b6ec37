"""fRVM-RL: the reinforcement-learning loop of Algorithm 3 (dissertation section 6.2.2).

    Initialization: the basis sample X^RVM and weights w of fRVM with practiced RV_practice
    and w_practice.
    for each mini-batch do
        Select a_t given s_t by ε-greedy; observe N samples (s_t, a_t, r_{t+1}, s_{t+1}).
        Set target y = r_{t+1} + γ max_a Q_{w,α,β}(s_{t+1}, a)
        Train fRVM
        w = (1 − c) w_t + c w_{t+1}
        Decrease ε = ε × c_ε
    end for

It is chapter 4's minibatch fitted-Q loop (:class:`sbrl.agents.fitted_q.FittedQAgent`,
unchanged) with three of its parts chosen:

- the **FA** is a :class:`sbrl.fa.FixedBasisRVM` whose ``basis`` is the practised basis
  (:mod:`sbrl.practice`): each minibatch a fresh fRVM fits the Bellman targets on it,
  re-estimating α, β, μ and Σ only (§6.2.1: μ = βΣΦᵀt, Σ = (βΦᵀΦ + αI)⁻¹, γ_i = 1 − α_iΣ_ii,
  α_i ← γ_i/μ_i², β ← (N − Σγ_i)/‖t − Φμ‖²); its μ is w_{t+1};
- the **blend** is :class:`FixedBasisBlend`: the target FA starts as the practised expansion
  (w_0 = w_practice) and takes w ← (1 − c) w_t + c w_{t+1} after every minibatch;
- **no filter** (``accept_all``: Algorithm 3 keeps every fRVM) and **no transfer**
  (``none``: "it does not need to maintain multiple RVMs and does not need to transfer RVs
  in each step").

The target FA is a :class:`sbrl.fa.target.KernelExpansion` over the practised basis; as
everywhere, a basis whose weight is exactly 0 is left out of the sum (it cannot change Q).
The fRVM's switched-off bases (α at its cap) have w_{t+1} = 0, so they fade by (1 − c).
"""

from __future__ import annotations

import numpy as np

from sbrl.fa.target import KernelExpansion
from sbrl.heuristics import UnionBlend

__all__ = ["FixedBasisBlend"]


class FixedBasisBlend:
    """Algorithm 3's weight update on a fixed basis: w ← (1 − c) w_t + c w_{t+1}.

    Composed of chapter 4's :class:`sbrl.heuristics.UnionBlend` (RV(FA) ∪ RV(new), w ←
    (1 − c) w + c w_new): when the new model's bases are the FA's own, the union adds
    nothing and the update is exactly Algorithm 3's. :meth:`apply` refuses a model whose
    bases are not the practised ``basis`` (so no basis is ever added); :meth:`initial_target`
    is the practised expansion, Q_0(x) = Σ_j w_0j k(x, b_j) + b_0. ``union`` is the agent
    config's blend (``blend: union``, ``blend_c``: c), as :func:`experiments._rl.build_heuristics`
    builds it."""

    def __init__(self, union: UnionBlend, basis: np.ndarray, weights: np.ndarray, intercept: float = 0.0):
        if not isinstance(union, UnionBlend):
            raise TypeError(f"FixedBasisBlend composes a UnionBlend (got {type(union).__name__})")
        self.union = union
        self.basis = np.array(basis, dtype=float)
        self.weights = np.array(weights, dtype=float).reshape(len(self.basis))
        self.intercept = float(intercept)

    @property
    def c(self) -> float:
        return self.union.c

    def initial_target(self, gamma: float, bounds) -> KernelExpansion:
        target = KernelExpansion(gamma, bounds)
        target.set(self.basis, self.weights, self.intercept)
        return target

    def apply(self, target: KernelExpansion, new) -> KernelExpansion:
        rv = np.asarray(new.relevance_vectors_, dtype=float)
        if rv.shape != self.basis.shape or not np.array_equal(rv, self.basis):
            raise ValueError("fRVM-RL blends models on its practised basis only: the new model's bases differ "
                             f"({rv.shape[0]} bases vs {self.basis.shape[0]})")
        return self.union.apply(target, new)
