"""The one RVM of chapter 5's RVM-RL (§5.2, Figure 5.1): relevance vectors with blended weights.

    Q(x) = Σ_i w_i k(x, x_i) + b,        x = [s, a]  (or [s, g, a] with the goal, §5.2.3)

Chapter 5 drops chapter 4's pair "minibatch RVM → target FA": "one RVM function approximation
is sufficient with an additional weight update rule and the novel relevant experience replay"
(chapter 5, introduction). Each batch fits a fresh RVM on the new samples plus the replayed
relevance-vector samples; its weights then enter this model by the weight update rule of
Algorithm 2, w ← (1 − c) w + c w_new, applied by :class:`sbrl.heuristics.UnionBlend` through
:meth:`union_blend` / :meth:`keep_only` (the same calls as :class:`sbrl.fa.target.KernelExpansion`).

Unlike :class:`~sbrl.fa.target.KernelExpansion` (RBF only, compiled for chapter 4's discrete
action sets), the kernel here is any :class:`sbrl.kernels.Kernel` — the product kernel
state × action (× goal) of §5.2.3 — and the model gives the input gradient that gradient
action search needs (eq. 5.1), and exposes its bases as ``relevance_vectors_`` so that RV
sampling (eq. 5.2) reads them exactly as from a fitted :class:`sbrl.fa.RVM`.
"""

from __future__ import annotations

import json

import numpy as np

from sbrl.fa.target import kept_among, union_merge
from sbrl.kernels import Kernel, ProductKernel, RBFKernel, kernel_from_dict

__all__ = ["BlendedRVM", "expansion_gradient"]


class BlendedRVM:
    """Q(x) = Σ_i w_i k(x, x_i) + b over the relevance vectors x_i, weights blended per batch.

    Parameters
    ----------
    kernel : sbrl.kernels.Kernel
        The fitted RVMs' kernel (e.g. ``sbrl.fa._base.resolve_kernel(rvm_template)``).
    n_features : int
        Input width d = dim(s) (+ dim(g)) + dim(a).

    It starts empty — Q ≡ 0, "the RVM-RL agent starts learning with no RV basis" (§5.3).
    Attributes ``relevance_vectors_`` (k, d), ``coef_`` (k,), ``intercept_``: as a fitted RVM.
    """

    def __init__(self, kernel: Kernel, n_features: int):
        if not isinstance(kernel, Kernel):
            raise TypeError(f"kernel must be a sbrl.kernels.Kernel (got {type(kernel).__name__})")
        self.kernel = kernel
        self.n_features = int(n_features)
        self.set(np.zeros((0, self.n_features)), np.zeros(0), 0.0)

    def __len__(self) -> int:
        return len(self.coef_)

    # ----- Q and its gradient --------------------------------------------------------------
    def predict(self, X) -> np.ndarray:
        """Q at each row of X (n, d): Φ(x) w + b (the mean estimate of §5.1.2)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if len(self.coef_) == 0:
            return np.full(len(X), self.intercept_)
        return self.kernel(X, self.relevance_vectors_) @ self.coef_ + self.intercept_

    def predict_gradient(self, X) -> np.ndarray:
        """∂Q/∂x at each row of X, (n, d): Σ_i w_i ∂k(x, x_i)/∂x — for the RBF kernel
        −2γ (x − x')ᵀ (w ⊙ Φ(x)) (§5.1.2; eq. 5.1 on the action columns), with the kernel's
        own input normalisation and, for a product kernel, the product rule
        (:meth:`sbrl.kernels.Kernel.gradient`)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        G = np.zeros(X.shape)
        if len(self.coef_):
            for i, x in enumerate(X):
                G[i] = self.coef_ @ self.kernel.gradient(x, self.relevance_vectors_)
        return G

    def input_gradient(self, X) -> np.ndarray:
        """:meth:`predict_gradient` vectorised over the rows of X, (n, d) (equal to rounding:
        the sums over the bases run in another order). Used by the lockstep action search."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if len(self.coef_) == 0:
            return np.zeros(X.shape)
        return expansion_gradient(self.kernel, X, self.relevance_vectors_, self.coef_)

    # ----- the weight update rule (Algorithm 2, applied by sbrl.heuristics.UnionBlend) ----------
    def set(self, centres, weights, intercept: float = 0.0) -> None:
        """Replace the bases and weights; bases with weight exactly 0 are dropped (they cannot
        change Q: "The weights for discarded RVs become zero", §4.1)."""
        weights = np.asarray(weights, dtype=float).ravel()
        centres = np.asarray(centres, dtype=float).reshape(len(weights), self.n_features)
        keep = weights != 0.0
        self.relevance_vectors_ = np.ascontiguousarray(centres[keep])
        self.coef_ = np.ascontiguousarray(weights[keep])
        self.intercept_ = float(intercept)

    def union_blend(self, centres, weights, c: float, intercept: float = 0.0) -> None:
        """RV ← RV ∪ RV(new);  w ← (1 − c) w + c w_new;  b ← (1 − c) b + c b_new (Algorithm 2).
        A basis missing on one side has weight 0 there; bases match by exact input vector
        (replayed samples are copies of the stored ones)."""
        merged_c, merged_w = union_merge(self.relevance_vectors_, self.coef_, centres, weights, c)
        self.set(merged_c, merged_w, (1.0 - c) * self.intercept_ + c * float(intercept))

    def keep_only(self, centres) -> None:
        """Drop every basis not among ``centres`` (exact match): UnionBlend's ``discarded="zero"``."""
        keep = kept_among(self.relevance_vectors_, centres)
        self.set(self.relevance_vectors_[keep], self.coef_[keep], self.intercept_)

    def n_active(self, threshold: float = 1e-5) -> int:
        """Bases with |w| > threshold."""
        return int(np.sum(np.abs(self.coef_) > threshold))

    # ----- snapshots (arrays + the kernel as JSON; no pickle) ---------------------------------------
    def save_npz(self, path) -> None:
        np.savez(path, __class__=np.array(type(self).__name__),
                 kernel=np.array(json.dumps(self.kernel.to_dict())),
                 relevance_vectors=self.relevance_vectors_, coef=self.coef_,
                 intercept=np.array(self.intercept_), n_features=np.array(self.n_features))

    @classmethod
    def load_npz(cls, path) -> "BlendedRVM":
        with np.load(path, allow_pickle=False) as data:
            if str(data["__class__"]) != cls.__name__:
                raise ValueError(f"{path} holds a {data['__class__']} snapshot, not a {cls.__name__}")
            fa = cls(kernel_from_dict(json.loads(str(data["kernel"]))), int(data["n_features"]))
            fa.set(data["relevance_vectors"], data["coef"], float(data["intercept"]))
        return fa


def expansion_gradient(kernel: Kernel, X, centres, weights, W=None) -> np.ndarray:
    """∂/∂x_i Σ_j w_j k(x_i, c_j) for every row x_i of X at once, (n, d) — with ``W`` (n, m),
    Σ_j W_ij w_j ∂k(x_i, c_j)/∂x_i (the product rule's other factors).

    For the RBF kernel, with the kernel's normalisation x̃ = (x − centre)/σ and
    v_ij = W_ij w_j k(x_i, c_j), this is eq. 5.1 summed over the bases,
    −2γ (x̃_i Σ_j v_ij − Σ_j v_ij c̃_j) / σ: two matrix products instead of one
    :meth:`~sbrl.kernels.Kernel.gradient` call per row. A product kernel (§5.2.3) applies
    the product rule, factor by factor; any other kernel falls back to
    :meth:`~sbrl.kernels.Kernel.gradient` row by row.
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    C = np.atleast_2d(np.asarray(centres, dtype=float))
    V = np.broadcast_to(np.asarray(weights, dtype=float), (len(X), len(C)))
    if W is not None:
        V = V * W
    if isinstance(kernel, RBFKernel):
        V = V * kernel(X, C)
        Xn, Cn = kernel.normalise(X), kernel.normalise(C)
        G = -2.0 * kernel.parts().gamma * (Xn * V.sum(axis=1)[:, None] - V @ Cn)
        _, scale = kernel.offset_scale()
        return G if scale is None else G * scale
    if isinstance(kernel, ProductKernel):
        factors = kernel._factors()
        values = [kern(X[:, cols], C[:, cols]) for kern, cols in factors]  # each (n, m)
        G = np.zeros(X.shape)
        for f, (kern, cols) in enumerate(factors):
            others = np.ones((len(X), len(C)))
            for g, v in enumerate(values):
                if g != f:
                    others *= v
            g_f = expansion_gradient(kern, X[:, cols], C[:, cols], V, others)
            if isinstance(cols, slice):
                G[:, cols] += g_f
            else:
                np.add.at(G, (slice(None), cols), g_f)
        return G
    return np.array([(V[i]) @ kernel.gradient(x, C) for i, x in enumerate(X)]).reshape(X.shape)
