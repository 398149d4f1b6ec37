"""The target function approximator of RVM-RL (Algorithm 2): a kernel expansion.

    Q(x) = Σ_i w_i k(x, x_i)      (+ b with a bias basis)

over the union of the relevance vectors of every accepted minibatch RVM (the "snapshot
bases"), with the weights blended as w ← (1 − c) w + c w_new (section 4.1). Bases that the
new RVM does not have enter the blend with w_new = 0; new bases enter with w = 0. With
c = 1 the target is exactly the newest accepted RVM; with c < 1 old bases fade
geometrically. Bases whose weight is exactly 0 are dropped (they cannot change Q).

It starts empty (Q ≡ 0: "empty features for RVM_0") and is the Q function the agent acts
with and takes its Bellman targets from. The kernel is :class:`sbrl.kernels.RBFKernel` on
inputs standardised by the uniform moments of the bounds; the expansion for one state and
every action runs compiled (:meth:`RBFKernel.expansion`, with the centres normalised
once): it is the action-selection cost of every environment step.
"""

from __future__ import annotations


import numpy as np

from sbrl.kernels import RBFKernel



def union_merge(centres: np.ndarray, weights: np.ndarray, new_centres: np.ndarray, new_weights: np.ndarray,
                c: float):
    """Algorithm 2's union blend of two kernel expansions: RV ← RV ∪ RV(new), w ← (1 − c) w +
    c w(new), a basis missing on one side weighing 0 there. Bases are matched by their exact
    input vector (transferred or replayed RVs are copies). Returns (centres, weights), the
    old bases first in their order, then the new ones."""
    d = centres.shape[1]
    index = {row.tobytes(): i for i, row in enumerate(centres)}
    merged_c = list(centres)
    merged_w = list((1.0 - c) * weights)
    new_centres = np.asarray(new_centres, dtype=float).reshape(-1, d)
    for row, w_new in zip(new_centres, np.asarray(new_weights, dtype=float).ravel()):
        i = index.get(row.tobytes())
        if i is None:
            index[row.tobytes()] = len(merged_c)
            merged_c.append(row)
            merged_w.append(c * w_new)
        else:
            merged_w[i] += c * w_new
    return np.array(merged_c).reshape(-1, d), np.array(merged_w)


def kept_among(centres: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """Mask of the rows of ``centres`` that are among ``wanted`` (exact input vectors): the
    bases a ``discard_zero`` blend keeps."""
    rows = {row.tobytes() for row in np.asarray(wanted, dtype=float).reshape(-1, centres.shape[1])}
    return np.array([row.tobytes() in rows for row in centres], dtype=bool)

class KernelExpansion:
    """Q(x) = Σ w_i k(x, x_i) + b for :class:`sbrl.kernels.RBFKernel` on bounded inputs."""

    def __init__(self, gamma: float, bounds):
        self.kernel = RBFKernel(gamma=gamma, bounds=bounds)
        if self.kernel.n_features is None:
            raise ValueError("KernelExpansion needs the input bounds (its kernel normalises by them)")
        self.gamma = float(gamma)
        d = self.kernel.n_features
        self.centres = np.zeros((0, d))
        self.weights = np.zeros(0)
        self.intercept = 0.0
        self._centres_n = np.zeros((0, d))

    def __len__(self) -> int:
        return len(self.weights)

    def predict(self, X: np.ndarray) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        if X.ndim != 2:
            X = np.atleast_2d(X)  # (slow for the per-step 2-D case, hence the test)
        if len(self.weights) == 0:
            return np.full(len(X), self.intercept)
        return self.kernel.expansion(X, self._centres_n, self.weights) + self.intercept

    def set(self, centres: np.ndarray, weights: np.ndarray, intercept: float = 0.0) -> None:
        d = self.kernel.n_features
        centres = np.asarray(centres, dtype=float).reshape(len(weights), d)
        keep = np.asarray(weights) != 0.0
        self.centres = np.ascontiguousarray(centres[keep])
        self.weights = np.ascontiguousarray(np.asarray(weights, dtype=float)[keep])
        self.intercept = float(intercept)
        self._centres_n = np.ascontiguousarray(self.kernel.normalise(self.centres))

    def union_blend(self, centres: np.ndarray, weights: np.ndarray, c: float, intercept: float = 0.0) -> None:
        """RV(FA) ← RV(FA) ∪ RV(new);  w(FA) ← (1 − c) w(FA) + c w(new)  (Algorithm 2).

        Bases are matched by their exact input vector (transferred RVs are copies)."""
        d = self.kernel.n_features
        centres = np.asarray(centres, dtype=float).reshape(len(weights), d)
        merged_c, merged_w = union_merge(self.centres.reshape(-1, d), self.weights, centres, weights, c)
        self.set(merged_c, merged_w, (1.0 - c) * self.intercept + c * intercept)

    def keep_only(self, centres: np.ndarray) -> None:
        """Drop every basis not in ``centres`` (matched by exact input vector): the
        ``discard_zero`` reading of "The weights for discarded RVs become zero"."""
        keep = kept_among(self.centres.reshape(-1, self.kernel.n_features), centres)
        self.set(self.centres[keep], self.weights[keep], self.intercept)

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
