"""The target function approximator of RVM-RL (Algorithm 2): a kernel expansion.

    Q(x) = Σ_i w_i k(x, x_i)      (+ b with a bias basis)

over the union of the relevance vectors of every accepted minibatch RVM (the "snapshot
bases"), with the weights blended as w ← (1 − c) w + c w_new (section 4.1). Bases that the
new RVM does not have enter the blend with w_new = 0; new bases enter with w = 0. With
c = 1 the target is exactly the newest accepted RVM; with c < 1 old bases fade
geometrically. Bases whose weight is exactly 0 are dropped (they cannot change Q).

It starts empty (Q ≡ 0: "empty features for RVM_0") and is the Q function the agent acts
with and takes its Bellman targets from. The RBF expansion for one state and every action
runs compiled (numba): it is the action-selection cost of every environment step.
"""

from __future__ import annotations


import numpy as np
from numba import njit

from sbrl.kernels import RBFKernel


@njit(cache=True)
def _rbf_expansion(Xn: np.ndarray, Cn: np.ndarray, w: np.ndarray, gamma: float) -> np.ndarray:
    """f(x_j) = Σ_i w_i exp(−γ ‖x̃_j − c̃_i‖²) for each normalised row x̃_j."""
    n, d = Xn.shape
    out = np.zeros(n)
    for j in range(n):
        total = 0.0
        for i in range(Cn.shape[0]):
            d2 = 0.0
            for k in range(d):
                diff = Xn[j, k] - Cn[i, k]
                d2 += diff * diff
            total += w[i] * np.exp(-gamma * d2)
        out[j] = total
    return out


class KernelExpansion:
    """Q(x) = Σ w_i k(x, x_i) + b for :class:`sbrl.kernels.RBFKernel` on bounded inputs."""

    def __init__(self, gamma: float, bounds):
        self.kernel = RBFKernel(gamma=gamma, bounds=bounds)
        offset, scale = self.kernel.offset_scale()  # the kernel's own normalisation
        if offset is None:
            raise ValueError("KernelExpansion needs the input bounds (its kernel normalises by them)")
        self._offset, self._scale = offset, scale
        self.gamma = float(gamma)
        d = len(offset)
        self.centres = np.zeros((0, d))
        self.weights = np.zeros(0)
        self.intercept = 0.0
        self._centres_n = np.zeros((0, d))

    def __len__(self) -> int:
        return len(self.weights)

    def _normalise(self, X: np.ndarray) -> np.ndarray:
        return (np.asarray(X, dtype=float) - self._offset) * self._scale

    def predict(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if len(self.weights) == 0:
            return np.full(len(X), self.intercept)
        return _rbf_expansion(self._normalise(X), self._centres_n, self.weights, self.gamma) + self.intercept

    def set(self, centres: np.ndarray, weights: np.ndarray, intercept: float = 0.0) -> None:
        d = len(self._offset)
        centres = np.asarray(centres, dtype=float).reshape(len(weights), d)
        keep = np.asarray(weights) != 0.0
        self.centres = np.ascontiguousarray(centres[keep])
        self.weights = np.ascontiguousarray(np.asarray(weights, dtype=float)[keep])
        self.intercept = float(intercept)
        self._centres_n = np.ascontiguousarray(self._normalise(self.centres))

    def union_blend(self, centres: np.ndarray, weights: np.ndarray, c: float, intercept: float = 0.0) -> None:
        """RV(FA) ← RV(FA) ∪ RV(new);  w(FA) ← (1 − c) w(FA) + c w(new)  (Algorithm 2).

        Bases are matched by their exact input vector (transferred RVs are copies)."""
        centres = np.asarray(centres, dtype=float).reshape(len(weights), len(self._offset))
        index = {row.tobytes(): i for i, row in enumerate(self.centres)}
        merged_c = list(self.centres)
        merged_w = list((1.0 - c) * self.weights)
        for row, w_new in zip(centres, np.asarray(weights, dtype=float)):
            i = index.get(row.tobytes())
            if i is None:
                index[row.tobytes()] = len(merged_c)
                merged_c.append(row)
                merged_w.append(c * w_new)
            else:
                merged_w[i] += c * w_new
        self.set(np.array(merged_c).reshape(-1, len(self._offset)), np.array(merged_w), (1.0 - c) * self.intercept + c * intercept)

    def n_active(self, threshold: float = 1e-5) -> int:
        """Bases with |w| > threshold (section 6.4's "active RVs")."""
        return int(np.sum(np.abs(self.weights) > threshold))

    def arrays(self) -> dict:
        """The expansion as plain arrays."""
        lower, upper = (np.asarray(b, dtype=float) for b in self.kernel.bounds)
        return {"centres": self.centres, "weights": self.weights, "intercept": np.array(self.intercept),
                "gamma": np.array(self.gamma), "lower": lower, "upper": upper}

    def save_npz(self, path) -> None:
        """Write to ``.npz`` in the :mod:`sbrl.fa` snapshot convention (``__class__`` + arrays)."""
        np.savez(path, __class__=np.array(type(self).__name__), **self.arrays())

    @classmethod
    def load_npz(cls, path) -> "KernelExpansion":
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        fa = cls(float(arrays["gamma"]), bounds=[arrays["lower"].tolist(), arrays["upper"].tolist()])
        fa.set(arrays["centres"], arrays["weights"], float(arrays["intercept"]))
        return fa
