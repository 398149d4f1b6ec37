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
chain rule of the normalisation: ∂k/∂x = -2γ k(x, y) (x̃ - ỹ) / σ.

:class:`RBFKernel` is the one implementation of this kernel in the package. The online RVMs
evaluate it once per RL step on a few rows, so it has a low-overhead path: its validated
standardisation and γ are read once per parameter value (:meth:`RBFKernel.parts`), small
matrices of fewer than 8 features are computed by a compiled loop (the values of ``cdist``,
which the others use, to rounding: the same bits where neither fuses multiply-adds), :meth:`RBFKernel.normalised_matrix` takes
already-normalised rows (e.g. cached relevance vectors), and :meth:`RBFKernel.expansion`
computes Σ_i w_i k(x, c_i) compiled (the RVM-RL target's action-selection cost,
:mod:`sbrl.fa.target`). The formula −γ‖x̃ − ỹ‖² is written once, in ``_rbf_exponent``.

Kernels are small scikit-learn style objects: constructor arguments are plain Python values
(floats, lists — what a Hydra config gives), ``get_params``/``set_params`` work, and
:meth:`Kernel.to_dict` / :func:`kernel_from_dict` round-trip them through JSON for the
``.npz`` snapshots (no pickle anywhere).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, Dict, Optional, Sequence, Union

import numpy as np
from numba import njit
from scipy.spatial.distance import cdist
from sklearn.base import BaseEstimator

__all__ = ["Kernel", "RBFKernel", "RBFParts", "ProductKernel", "kernel_from_dict", "make_kernel", "to_builtin"]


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


# -- the RBF formula, in one place ------------------------------------------------------
@njit(inline="always")
def _rbf_exponent(Xn, j, Yn, i, d, gamma):
    """−γ ‖x̃_j − ỹ_i‖² over the first d features, the squares summed in order (as cdist
    does below 8 features); ``exp`` of it is the kernel value. (Written −γ·d², not with a
    precomputed −γ: the same bits, but numba's expansion loop runs ~10% faster so.)"""
    d2 = 0.0
    for k in range(d):
        diff = Xn[j, k] - Yn[i, k]
        d2 += diff * diff
    return -gamma * d2


@njit(cache=True)
def _rbf_exponents(Xn, Yn, gamma):
    """E[j, i] = −γ ‖x̃_j − ỹ_i‖² for normalised rows (2-D float64 arrays)."""
    n, d = Xn.shape
    m = Yn.shape[0]
    out = np.empty((n, m))
    for j in range(n):
        for i in range(m):
            out[j, i] = _rbf_exponent(Xn, j, Yn, i, d, gamma)
    return out


@njit(cache=True)
def _rbf_expansion(Xn, Cn, w, gamma):
    """f(x̃_j) = Σ_i w_i exp(−γ ‖x̃_j − c̃_i‖²) for each normalised row x̃_j (2-D float64
    arrays Xn, Cn; w float64 of length len(Cn))."""
    n, d = Xn.shape
    out = np.zeros(n)
    for j in range(n):
        total = 0.0
        for i in range(Cn.shape[0]):
            total += w[i] * np.exp(_rbf_exponent(Xn, j, Cn, i, d, gamma))
        out[j] = total
    return out


#: The compiled matrix is used below this many features (cdist sums the squares in order
#: there too, so both give the same bits where neither fuses multiply-adds, as on x86-64;
#: tests/test_kernels.py asserts the rounding bound; from 8 features on cdist may sum them in
#: another order) and up to this many entries (beyond, cdist is as fast or faster).
_COMPILED_MAX_FEATURES = 8
_COMPILED_MAX_ENTRIES = 4096


def _rbf_matrix(Xn: np.ndarray, Yn: np.ndarray, gamma: float) -> np.ndarray:
    """exp(−γ ‖x̃ − ỹ‖²) for every pair of normalised rows: shape (n, m). Either way the
    squared distances are computed directly (no ‖x‖² + ‖y‖² − 2xᵀy cancellation), so the
    diagonal of K(X, X) is exactly 1 and no entry exceeds 1."""
    if Xn.shape[1] < _COMPILED_MAX_FEATURES and Xn.shape[0] * Yn.shape[0] <= _COMPILED_MAX_ENTRIES:
        # C order: one compiled specialisation (a no-op for the normalised, fresh arrays)
        K = _rbf_exponents(np.ascontiguousarray(Xn, dtype=float), np.ascontiguousarray(Yn, dtype=float), gamma)
    else:
        K = cdist(Xn, Yn, "sqeuclidean")
        K *= -gamma
    return np.exp(K, out=K)


class RBFParts:
    """An :class:`RBFKernel`'s parameters, validated and derived once: ``gamma`` = γ as a
    float, ``offset`` = centre and ``scale`` = 1/σ of the standardisation (read-only arrays;
    None without bounds), ``n_features`` (None without bounds). ``gamma_param`` and
    ``bounds_param`` are the parameter objects they were read from."""

    __slots__ = ("gamma_param", "bounds_param", "gamma", "offset", "scale", "n_features")

    def __init__(self, kernel: "RBFKernel"):
        kernel._check()
        self.gamma_param, self.bounds_param = kernel.gamma, kernel.bounds
        self.gamma = float(kernel.gamma)
        lower, width = kernel._lower_width()
        if lower is None:
            self.offset = self.scale = self.n_features = None
        else:
            self.offset, self.scale = lower + width / 2.0, np.sqrt(12.0) / width
            self.offset.setflags(write=False)
            self.scale.setflags(write=False)
            self.n_features = int(lower.shape[0])


_RBF_PARAMS = frozenset(("gamma", "bounds"))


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

    The validated parameters are cached (:meth:`parts`) and re-read whenever ``gamma`` or
    ``bounds`` is assigned (``set_params`` or attribute assignment) or replaced by another
    object; change them that way, not by modifying a ``bounds`` list in place. The cache is
    not part of the kernel's state: ``get_params``, ``clone``, copies, pickles and
    :meth:`to_dict` see only the parameters.
    """

    def __init__(self, gamma: float = 1.0, bounds: Optional[Sequence[Sequence[float]]] = None):
        self.gamma = gamma
        self.bounds = bounds
        self._check()

    # -- parameters ------------------------------------------------------------------
    def __setattr__(self, name: str, value: Any) -> None:
        if name in _RBF_PARAMS:
            self.__dict__.pop("_parts", None)
        super().__setattr__(name, value)

    def __getstate__(self):
        state = dict(super().__getstate__())
        state.pop("_parts", None)
        return state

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

    def parts(self) -> RBFParts:
        """The validated parameters (:class:`RBFParts`), read once: the same object while
        ``gamma`` and ``bounds`` are not reassigned (so it can key caches of values derived
        from them, e.g. normalised relevance vectors). Raises ValueError on invalid ones."""
        p = self.__dict__.get("_parts")
        if p is None or p.gamma_param is not self.gamma or p.bounds_param is not self.bounds:
            p = RBFParts(self)
            self.__dict__["_parts"] = p  # not through __setattr__: a cache, not a parameter
        return p

    def offset_scale(self):
        """(centre, 1/σ) of the standardisation x̃ = (x − centre) / σ, or (None, None);
        read-only arrays."""
        p = self.parts()
        return p.offset, p.scale

    @property
    def n_features(self) -> Optional[int]:
        """d when ``bounds`` fixes it, else None."""
        return self.parts().n_features

    @staticmethod
    def _standardise(X: np.ndarray, p: RBFParts) -> np.ndarray:
        if p.offset is None:
            return X
        if X.shape[1] != p.n_features:
            raise ValueError(f"X has {X.shape[1]} features but bounds have {p.n_features}")
        return (X - p.offset) * p.scale

    def normalise(self, X: Any) -> np.ndarray:
        """x̃ = (x - centre) / σ row-wise (identity without bounds)."""
        return self._standardise(_as_2d(X, "X"), self.parts())

    # -- kernel ----------------------------------------------------------------------
    def __call__(self, X: Any, Y: Any = None) -> np.ndarray:
        p = self.parts()
        Xn = self._standardise(_as_2d(X, "X"), p)
        Yn = Xn if Y is None else self._standardise(_as_2d(Y, "Y"), p)
        if Xn.shape[1] != Yn.shape[1]:
            raise ValueError(f"X has {Xn.shape[1]} features but Y has {Yn.shape[1]}")
        return _rbf_matrix(Xn, Yn, p.gamma)

    def normalised_matrix(self, Xn: np.ndarray, Yn: Optional[np.ndarray] = None) -> np.ndarray:
        """The kernel matrix of rows already normalised by :meth:`normalise`: bit for bit
        ``self(X, Y)`` for ``Xn = normalise(X)``, ``Yn = normalise(Y)``, without the
        validation (2-D float arrays of equal width are assumed). ``Yn=None`` means Xn."""
        return _rbf_matrix(Xn, Xn if Yn is None else Yn, self.parts().gamma)

    def expansion(self, X: Any, Cn: np.ndarray, w: np.ndarray) -> np.ndarray:
        """f(x_j) = Σ_i w_i k(x_j, c_i) for each row of X (n, d), a kernel expansion over
        centres given already normalised, ``Cn = normalise(C)`` (m, d), with weights ``w``
        (m,): one compiled loop (Cn and w: float64 ndarrays, C-contiguous for numba's one
        specialisation; not checked). Equals ``self(X, C) @ w`` up to rounding: the sum
        runs over the centres in order, and the exponential is numba's, not numpy's."""
        p = self.parts()
        return _rbf_expansion(self._standardise(_as_2d(X, "X"), p), Cn, w, p.gamma)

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
