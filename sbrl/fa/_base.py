"""Shared parts of the RVM estimators: prediction (eq. 2.15–2.16), the gradient of the mean
for action search (eq. 5.1), and ``.npz`` snapshots (arrays + a JSON string, never pickle)."""

from __future__ import annotations

import json
import weakref
from typing import Any, Callable, Dict, Tuple

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.exceptions import NotFittedError

from ..kernels import Kernel, RBFKernel, kernel_from_dict, make_kernel, to_builtin
from ._validation import check_X

SNAPSHOT_FORMAT = 1

_BLAS_LIBS = None


def _blas_libs():
    global _BLAS_LIBS
    if _BLAS_LIBS is None:
        import scipy.linalg.cython_blas  # noqa: F401 - the BLAS numba's np.dot calls: load it first
        from threadpoolctl import ThreadpoolController

        _BLAS_LIBS = list(ThreadpoolController().select(user_api="blas").lib_controllers)
    return _BLAS_LIBS


class _SingleThreadedBlas:
    """Sets every BLAS library found (at first use) to one thread and restores the previous
    counts on exit; nesting is fine. The same effect as threadpoolctl's
    ``ThreadpoolController().limit(limits=1, user_api="blas")``, at ~2 µs instead of ~50 µs
    per use (online fits enter it once per ``partial_fit``)."""

    __slots__ = ("_saved",)

    def __enter__(self):
        saved = []
        for lib in _blas_libs():
            n = lib.get_num_threads()
            saved.append((lib, n))
            if n != 1:
                lib.set_num_threads(1)
        self._saved = saved
        return self

    def __exit__(self, *exc):
        for lib, n in reversed(self._saved):
            if n != 1:
                lib.set_num_threads(n)
        return False


def single_threaded_blas():
    """Context manager limiting BLAS — numpy's and scipy's, which the compiled sequential
    algorithm calls — to one thread. Every RVM fit runs in it: the linear algebra is many
    small (M × M, M ≈ 10) operations, for which waking BLAS worker threads costs far more
    than it saves (about 4× slower on 2 cores), and a multi-threaded product's summation
    order, hence its last bits, can change from run to run; one thread keeps fits exactly
    reproducible."""
    return _SingleThreadedBlas()


def resolve_kernel(est: Any) -> Kernel:
    """The kernel an estimator fits with, frozen (cloned) so later ``set_params`` calls do
    not change a fitted model."""
    return clone(make_kernel(est.kernel, est.gamma, est.bounds))


def kernel_features(kernel: Kernel) -> Any:
    """Number of input features a kernel fixes through its bounds (None if it does not)."""
    return getattr(kernel, "n_features", None)


#: Per-estimator caches of derived, read-only values (kept outside the estimators'
#: ``__dict__``: scikit-learn requires predict to leave it unchanged, and clones, copies and
#: snapshots should not carry them).
_CACHES: "weakref.WeakKeyDictionary[Any, Dict[str, Any]]" = weakref.WeakKeyDictionary()


def fast_cache(owner: Any) -> Dict[str, Any]:
    cache = _CACHES.get(owner)
    if cache is None:
        cache = _CACHES[owner] = {}
    return cache


def validated_once(est: BaseEstimator, check: Callable[[], Any]) -> Any:
    """``check()``'s result, computed again only when one of ``est``'s hyperparameters is
    another object than when it last ran: the online estimators validate in ``partial_fit``,
    which runs once per RL step. (Parameters are replaced, not modified in place, as
    scikit-learn's ``set_params`` does; the parameter names are read off ``__init__`` once
    per class.)"""
    cls = type(est)
    names = cls.__dict__.get("_param_names")
    if names is None:  # scikit-learn reads them off __init__'s signature: slow, so once
        names = cls._param_names = tuple(cls._get_param_names())
    values = tuple(getattr(est, name) for name in names)
    cache = fast_cache(est)
    entry = cache.get("validated")
    if entry is None or any(a is not b for a, b in zip(values, entry[0])):
        entry = cache["validated"] = (values, check())
    return entry[1]


class SnapshotMixin:
    """``save_npz(path)`` / ``load_npz(path)``: the hyperparameters as one JSON string and the
    learned state as plain arrays; loading uses ``allow_pickle=False``."""

    #: learned attributes written to / read from a snapshot (subclasses extend)
    _snapshot_attrs: Tuple[str, ...] = ()

    def _snapshot_arrays(self) -> Dict[str, np.ndarray]:
        out = {}
        for name in self._snapshot_attrs:
            value = getattr(self, name, None)
            if value is not None:
                out[name] = np.asarray(value, dtype=float if isinstance(value, float) else None)
        return out

    def _restore_arrays(self, arrays: Dict[str, np.ndarray]) -> None:
        for name in self._snapshot_attrs:
            if name in arrays:
                a = arrays[name]
                setattr(self, name, a.item() if a.ndim == 0 else a)

    def save_npz(self, path: Any) -> None:
        """Write the estimator to ``path`` (an ``.npz`` file)."""
        params = to_builtin(self.get_params(deep=False))
        arrays = self._snapshot_arrays()
        np.savez(
            path,
            __class__=np.array(type(self).__name__),
            __params__=np.array(json.dumps(params)),
            __format__=np.array(SNAPSHOT_FORMAT),
            **arrays,
        )

    @classmethod
    def load_npz(cls, path: Any):
        """Rebuild an estimator saved with :meth:`save_npz`."""
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        name = str(arrays.pop("__class__"))
        if name != cls.__name__:
            raise ValueError(f"{path} holds a {name} snapshot, not a {cls.__name__}")
        params = json.loads(str(arrays.pop("__params__")))
        arrays.pop("__format__", None)
        if isinstance(params.get("kernel"), dict):
            params["kernel"] = kernel_from_dict(params["kernel"])
        est = cls(**params)
        est._restore_arrays(arrays)
        est._after_load()
        return est

    def _after_load(self) -> None:
        if hasattr(self, "beta_"):
            self.kernel_ = resolve_kernel(self)


class BaseRVM(SnapshotMixin, RegressorMixin, BaseEstimator):
    """A fitted sparse Bayesian kernel regressor f(x) = Σ_j w_j k(x, x_j) (+ b).

    Learned attributes used here (set by subclasses):
    ``relevance_vectors_`` (k, d), ``coef_`` (k,), ``intercept_`` (float, 0.0 without a bias
    basis), ``sigma_`` — the posterior covariance Σ of (coef_, intercept_), shape (k+1, k+1)
    when ``bias=True`` (last row/column: the bias) and (k, k) otherwise — and ``beta_``.
    """

    _snapshot_attrs = (
        "relevance_vectors_",
        "coef_",
        "alpha_",
        "intercept_",
        "intercept_alpha_",
        "sigma_",
        "beta_",
        "n_iter_",
        "log_marginal_likelihood_",
        "scores_",
        "n_features_in_",
    )

    def _check_fitted(self) -> None:
        if not hasattr(self, "beta_"):
            raise NotFittedError(
                f"This {type(self).__name__} instance is not fitted yet; call fit before predict."
            )

    def _rv_normalised(self, X: np.ndarray):
        """The relevance vectors normalised by ``kernel_`` when it is an RBFKernel that
        applies to X (then :meth:`RBFKernel.normalised_matrix` gives the kernel values),
        else None. Cached while ``relevance_vectors_`` is the same array (fitted attributes
        are replaced, never modified in place) and the kernel's parameters are unchanged."""
        kern, rv = self.kernel_, self.relevance_vectors_
        if type(kern) is not RBFKernel or type(rv) is not np.ndarray or X.ndim != 2 or rv.ndim != 2 or X.shape[1] != rv.shape[1]:
            return None
        parts = kern.parts()
        if parts.n_features is not None and X.shape[1] != parts.n_features:
            return None
        cache = fast_cache(self)
        entry = cache.get("rv")
        if entry is None or entry[0] is not rv or entry[1] is not parts:
            entry = cache["rv"] = (rv, parts, kern.normalise(rv))
        return entry[2]

    def _rv_kernel(self, X: np.ndarray) -> np.ndarray:
        """k(x, x_j) for every row of X and relevance vector x_j: shape (n, k), the values
        of ``kernel_(X, relevance_vectors_)``; for an RBFKernel with the relevance vectors
        normalised once (:meth:`_rv_normalised`)."""
        rvn = self._rv_normalised(X)
        if rvn is None:
            return self.kernel_(X, self.relevance_vectors_)
        kern = self.kernel_
        return kern.normalised_matrix(kern.normalise(X), rvn)

    def _features(self, X: np.ndarray, K: Any = None) -> np.ndarray:
        """φ(x) = [k(x, x_1), ..., k(x, x_k), 1 (bias)] for each row: shape (n, k [+1]).
        ``K``: the kernel part k(x, x_j) if already computed."""
        k = len(self.relevance_vectors_)
        if K is None:
            K = self._rv_kernel(X) if k else np.zeros((len(X), 0))
        if not self.bias:
            return K
        Phi = np.empty((len(X), k + 1))
        Phi[:, :k] = K
        Phi[:, k] = 1.0
        return Phi

    def _weights(self) -> np.ndarray:
        return np.append(self.coef_, self.intercept_) if self.bias else np.asarray(self.coef_, dtype=float)

    def predict(self, X: Any, return_std: bool = False):
        """Predictive mean f(x) = μᵀφ(x) (eq. 2.15) and, with ``return_std=True``, the
        predictive std sqrt(1/β + φ(x)ᵀ Σ φ(x)) (eq. 2.16). X must be 2-D (n, d)."""
        self._check_fitted()
        X = check_X(X, n_features=getattr(self, "n_features_in_", None), estimator=self, copy=False)
        return self._predict_checked(X, return_std)

    def _predict_checked(self, X: np.ndarray, return_std: bool = False, K: Any = None):
        """:meth:`predict` on an X that has passed ``check_X`` (``K`` as in _features)."""
        Phi = self._features(X, K)
        mean = Phi @ self._weights()
        if not return_std:
            return mean
        var = 1.0 / self.beta_ + np.maximum(np.einsum("ij,jk,ik->i", Phi, self.sigma_, Phi), 0.0)
        return mean, np.sqrt(var)

    def predict_gradient(self, X: Any) -> np.ndarray:
        """∂f(x)/∂x of the predictive mean at each row of X, shape (n, d): the gradient used
        by continuous action search (eq. 5.1; the action columns are the last dim(a))."""
        self._check_fitted()
        X = check_X(X, n_features=getattr(self, "n_features_in_", None), estimator=self)
        G = np.zeros(X.shape)
        if len(self.relevance_vectors_) == 0:
            return G
        for i, x in enumerate(X):
            G[i] = self.coef_ @ self.kernel_.gradient(x, self.relevance_vectors_)
        return G

    @property
    def n_relevance_vectors_(self) -> int:
        """Number of kernel bases in the model (the bias is not counted)."""
        self._check_fitted()
        return int(len(self.relevance_vectors_))
