"""Kernels for the RVM function approximators.

The dissertation uses one kernel throughout: the Gaussian (RBF) kernel on inputs normalised
by known bounds ("the radial basis function (RBF) kernel with normalized input", section
4.2.1),

    k(x, x') = exp(-γ ‖x̃ - x̃'‖²),      x̃ = (x - centre) / σ,
    centre = (lower + upper) / 2,        σ = (upper - lower) / √12.

"Normalized" is read as standardised — zero mean and unit variance — with the moments of the
uniform distribution on the known bounds, the way Anderson's group standardises network
inputs, but fixed by the bounds rather than by a sample, so that kernels of successive
minibatch RVMs (and their transferred RVs) agree. The reading matters: it scales γ by 12
against inputs mapped to [0, 1]. With it the dissertation's γ_k values work as published
(mountain car γ_k = 0.1 learns; on [0, 1] inputs the same γ_k gives a near-constant kernel
with 3-4 RVs that does not learn in 60 minibatches — our pilot runs).

and, in chapter 5 (section 5.2.3), the product of such kernels over separate groups of input
columns (state × action × goal):

    k((s, a, g), (s', a', g')) = k_s(s, s') · k_a(a, a') · k_g(g, g').

Action search (section 5.1.2, eq. 5.1) needs the gradient of the kernel with respect to its
first argument; :meth:`RBFKernel.gradient` returns it in *raw* input units, i.e. through the
chain rule of the normalisation: ∂k/∂x = -2γ k(x, y) (x̃ - ỹ) / (upper - lower).

Kernels are small scikit-learn style objects: constructor arguments are plain Python values
(floats, lists — what a Hydra config gives), ``get_params``/``set_params`` work, and
:meth:`Kernel.to_dict` / :func:`kernel_from_dict` round-trip them through JSON for the
``.npz`` snapshots (no pickle anywhere).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, Dict, Optional, Sequence, Union

import numpy as np
from scipy.spatial.distance import cdist
from sklearn.base import BaseEstimator

__all__ = ["Kernel", "RBFKernel", "ProductKernel", "kernel_from_dict", "make_kernel", "to_builtin"]


def to_builtin(value: Any) -> Any:
    """Convert numpy arrays/scalars, tuples and config containers (e.g. OmegaConf's
    ListConfig) to plain Python lists/floats/ints, recursively, so that the value can be
    written as JSON."""
    if isinstance(value, (str, bool)) or value is None:
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (int, float)):
        return value
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, slice):
        return {"slice": [value.start, value.stop, value.step]}
    if isinstance(value, dict) or hasattr(value, "items"):
        return {str(k): to_builtin(v) for k, v in value.items()}
    if isinstance(value, Kernel):
        return value.to_dict()
    if isinstance(value, Sequence) or hasattr(value, "__iter__"):
        return [to_builtin(v) for v in value]
    raise TypeError(f"cannot serialise a value of type {type(value).__name__}")


def _as_2d(X: Any, name: str) -> np.ndarray:
    X = np.asarray(X, dtype=float)
    if X.ndim != 2:
        raise ValueError(f"{name} must be 2-D (n_samples, n_features); got shape {X.shape}")
    return X


class Kernel(BaseEstimator, ABC):
    """Base class: a positive (semi-)definite function k(x, y) on rows of 2-D arrays."""

    @abstractmethod
    def __call__(self, X: Any, Y: Any = None) -> np.ndarray:
        """Kernel matrix K[i, j] = k(X[i], Y[j]) of shape (n, m); ``Y=None`` means ``Y=X``."""

    @abstractmethod
    def gradient(self, x: Any, Y: Any) -> np.ndarray:
        """G[j] = ∂k(x, Y[j]) / ∂x for one point ``x`` of shape (d,): an (m, d) array."""

    @abstractmethod
    def diag(self, X: Any) -> np.ndarray:
        """k(X[i], X[i]) for every row: shape (n,)."""

    def to_dict(self) -> Dict[str, Any]:
        """A JSON-ready description; :func:`kernel_from_dict` rebuilds the kernel."""
        return {"type": type(self).__name__, **to_builtin(self.get_params(deep=False))}


class RBFKernel(Kernel):
    """Gaussian kernel k(x, y) = exp(-γ ‖x̃ - ỹ‖²) on bound-normalised inputs.

    Parameters
    ----------
    gamma : float, default=1.0
        Inverse squared width γ > 0 (the dissertation's γ_k). Same convention as
        scikit-learn's ``rbf_kernel`` and sklearn-rvm's ``EMRVR(gamma=...)``: no factor ½.
    bounds : None or (lower, upper), default=None
        Known input ranges, two length-d sequences. Each input is standardised,
        x̃ = (x - centre) / σ with centre = (lower + upper)/2 and σ = (upper - lower)/√12
        (zero mean, unit variance if uniform on the bounds), before the distance is taken,
        so γ is in units of the normalised input (γ_k = 0.1 on normalised mountain-car
        state-actions, as in section 4.2.1). ``None`` uses the raw inputs.
    """

    def __init__(self, gamma: float = 1.0, bounds: Optional[Sequence[Sequence[float]]] = None):
        self.gamma = gamma
        self.bounds = bounds
        self._check()

    # -- parameters ------------------------------------------------------------------
    def _check(self) -> None:
        g = self.gamma
        ok = isinstance(g, (int, float, np.integer, np.floating)) and not isinstance(g, bool)
        if not ok or not np.isfinite(float(g)) or float(g) <= 0:
            raise ValueError(f"gamma must be a finite number > 0 (got {g!r})")

    def _lower_width(self):
        """(lower, upper - lower) as float arrays, or (None, None) without bounds (checked)."""
        if self.bounds is None:
            return None, None
        try:
            lower, upper = (np.asarray(list(b), dtype=float) for b in self.bounds)
        except (TypeError, ValueError):
            raise ValueError(
                f"bounds must be a pair (lower, upper) of equal-length sequences (got {self.bounds!r})"
            ) from None
        if lower.ndim != 1 or lower.shape != upper.shape:
            raise ValueError(
                f"bounds must be a pair (lower, upper) of equal-length sequences "
                f"(got shapes {lower.shape} and {upper.shape})"
            )
        width = upper - lower
        if not np.all(np.isfinite(width)) or np.any(width <= 0):
            raise ValueError(f"bounds need finite lower < upper in every dimension (got {self.bounds!r})")
        return lower, width

    def offset_scale(self):
        """(centre, 1/σ) of the standardisation x̃ = (x − centre) / σ, or (None, None)."""
        lower, width = self._lower_width()
        if lower is None:
            return None, None
        return lower + width / 2.0, np.sqrt(12.0) / width

    @property
    def n_features(self) -> Optional[int]:
        """d when ``bounds`` fixes it, else None."""
        lower, _ = self._lower_width()
        return None if lower is None else lower.shape[0]

    def normalise(self, X: Any) -> np.ndarray:
        """x̃ = (x - centre) / σ row-wise (identity without bounds)."""
        X = _as_2d(X, "X")
        offset, scale = self.offset_scale()
        if offset is None:
            return X
        if X.shape[1] != offset.shape[0]:
            raise ValueError(f"X has {X.shape[1]} features but bounds have {offset.shape[0]}")
        return (X - offset) * scale

    # -- kernel ----------------------------------------------------------------------
    def __call__(self, X: Any, Y: Any = None) -> np.ndarray:
        self._check()
        Xn = self.normalise(X)
        Yn = Xn if Y is None else self.normalise(Y)
        if Xn.shape[1] != Yn.shape[1]:
            raise ValueError(f"X has {Xn.shape[1]} features but Y has {Yn.shape[1]}")
        # cdist computes ‖x - y‖² directly (no ‖x‖² + ‖y‖² - 2xᵀy cancellation), so the
        # diagonal of K(X, X) is exactly 1 and no entry exceeds 1.
        K = cdist(Xn, Yn, "sqeuclidean")
        K *= -float(self.gamma)
        return np.exp(K, out=K)

    def gradient(self, x: Any, Y: Any) -> np.ndarray:
        """∂k(x, Y[j]) / ∂x = -2γ k(x, Y[j]) (x̃ - Ỹ[j]) / σ: shape (m, d).

        This is eq. 5.1 of the dissertation per relevance vector; the division by σ (the
        normalisation's scale) converts the derivative from normalised to raw input units.
        """
        x = np.asarray(x, dtype=float).reshape(1, -1)
        Y = _as_2d(Y, "Y")
        if x.shape[1] != Y.shape[1]:
            raise ValueError(f"x has {x.shape[1]} features but Y has {Y.shape[1]}")
        xn, Yn = self.normalise(x), self.normalise(Y)
        k = self(x, Y)[0]  # (m,)
        grad = -2.0 * float(self.gamma) * k[:, None] * (xn - Yn)
        _, scale = self.offset_scale()
        return grad if scale is None else grad * scale

    def diag(self, X: Any) -> np.ndarray:
        return np.ones(_as_2d(X, "X").shape[0])


def _resolve_dims(dims: Any) -> Union[slice, np.ndarray]:
    """One factor's columns: a slice, a {"slice": [...]} dict (from JSON) or a list of ints."""
    if isinstance(dims, slice):
        return dims
    if isinstance(dims, dict) or (hasattr(dims, "keys") and "slice" in dims):
        return slice(*list(dims["slice"]))
    idx = np.asarray(list(dims) if not np.isscalar(dims) else [dims])
    if idx.ndim != 1 or idx.size == 0 or not np.issubdtype(idx.dtype, np.integer):
        raise ValueError(f"dims entries must be non-empty lists of column indices or slices (got {dims!r})")
    return idx.astype(int)


class ProductKernel(Kernel):
    """Product of kernels over groups of input columns (section 5.2.3).

    k(x, y) = Π_f k_f(x[dims[f]], y[dims[f]]), e.g. state × action × goal with
    ``ProductKernel([RBFKernel(...), RBFKernel(...), RBFKernel(...)], dims=[[0, 1], [2], [3, 4]])``.

    Parameters
    ----------
    kernels : list of Kernel
        The factors (any :class:`Kernel`; Hydra builds them from nested ``_target_`` configs).
    dims : list of (list of int | slice)
        Which input columns each factor sees; one entry per kernel.
    """

    def __init__(self, kernels: Sequence[Kernel], dims: Sequence[Any]):
        self.kernels = kernels
        self.dims = dims
        self._check()

    def _check(self) -> None:
        kernels = list(self.kernels)
        if not kernels or not all(isinstance(k, Kernel) for k in kernels):
            raise ValueError("kernels must be a non-empty list of Kernel instances")
        if len(list(self.dims)) != len(kernels):
            raise ValueError(f"dims needs one entry per kernel ({len(kernels)}); got {len(list(self.dims))}")

    def _factors(self):
        self._check()
        return list(zip(list(self.kernels), [_resolve_dims(d) for d in self.dims]))

    def __call__(self, X: Any, Y: Any = None) -> np.ndarray:
        X = _as_2d(X, "X")
        Y = X if Y is None else _as_2d(Y, "Y")
        K = np.ones((X.shape[0], Y.shape[0]))
        for kern, cols in self._factors():
            K *= kern(X[:, cols], Y[:, cols])
        return K

    def gradient(self, x: Any, Y: Any) -> np.ndarray:
        """Product rule: ∂k/∂x[dims_f] = (∂k_f/∂x[dims_f]) · Π_{g≠f} k_g; overlapping
        column groups add up."""
        x = np.asarray(x, dtype=float).reshape(1, -1)
        Y = _as_2d(Y, "Y")
        factors = self._factors()
        values = [kern(x[:, cols], Y[:, cols])[0] for kern, cols in factors]  # each (m,)
        G = np.zeros((Y.shape[0], x.shape[1]))
        for f, (kern, cols) in enumerate(factors):
            others = np.prod([v for g, v in enumerate(values) if g != f], axis=0) if len(values) > 1 else 1.0
            g_f = kern.gradient(x[0, cols], Y[:, cols]) * np.reshape(others, (-1, 1))
            if isinstance(cols, slice):
                G[:, cols] += g_f
            else:
                np.add.at(G, (slice(None), cols), g_f)
        return G

    def diag(self, X: Any) -> np.ndarray:
        X = _as_2d(X, "X")
        d = np.ones(X.shape[0])
        for kern, cols in self._factors():
            d *= kern.diag(X[:, cols])
        return d

    def to_dict(self) -> Dict[str, Any]:
        return {
            "type": "ProductKernel",
            "kernels": [k.to_dict() for k in self.kernels],
            "dims": [to_builtin(d) for d in self.dims],
        }


_KERNELS = {"RBFKernel": RBFKernel, "ProductKernel": ProductKernel}


def kernel_from_dict(spec: Dict[str, Any]) -> Kernel:
    """Inverse of :meth:`Kernel.to_dict`."""
    spec = dict(spec)
    kind = spec.pop("type", None)
    if kind not in _KERNELS:
        raise ValueError(f"unknown kernel type {kind!r}; expected one of {sorted(_KERNELS)}")
    if kind == "ProductKernel":
        return ProductKernel([kernel_from_dict(k) for k in spec["kernels"]], spec["dims"])
    return _KERNELS[kind](**spec)


KernelLike = Union[str, Kernel]


def make_kernel(kernel: KernelLike, gamma: float, bounds: Any) -> Kernel:
    """The estimators' kernel: ``"rbf"`` → ``RBFKernel(gamma, bounds)``; a :class:`Kernel`
    instance is used as is (then ``gamma`` and ``bounds`` are ignored)."""
    if isinstance(kernel, Kernel):
        return kernel
    if isinstance(kernel, str) and kernel.lower() == "rbf":
        return RBFKernel(gamma=gamma, bounds=bounds)
    raise ValueError(f"kernel must be 'rbf' or a sbrl.kernels.Kernel instance (got {kernel!r})")
