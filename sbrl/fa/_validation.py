"""Input and hyperparameter checks shared by the RVM estimators of :mod:`sbrl.fa`.

Inputs go through scikit-learn's own validation (``check_array``, ``column_or_1d``); its
messages are folded onto one line. An input that is already what the estimator works on —
a finite float64 ndarray of the right shape — is passed through without the ~50 µs of
``check_array``: the online RVM validates one row per reinforcement-learning step.
"""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np
from sklearn.utils import check_array, column_or_1d

_F64 = np.dtype(np.float64)


def _one_line(err: Exception) -> Exception:
    return type(err)(" ".join(str(err).split()))


def _all_finite(a: np.ndarray) -> bool:
    """np.isfinite(a).all(), faster for the few-element arrays of online use."""
    if a.size <= 64:
        return all(map(math.isfinite, a.ravel().tolist()))
    return bool(np.isfinite(a).all())


def _features_error(name: str, d: int, n_features: int, estimator: Any) -> ValueError:
    who = type(estimator).__name__ if estimator is not None else "the model"
    return ValueError(f"{name} has {d} features, but {who} is expecting {n_features} features as input.")


def check_X(X: Any, name: str = "X", n_features: Optional[int] = None, allow_empty: bool = False,
            estimator: Any = None, copy: bool = True) -> np.ndarray:
    """A finite float array of shape (n, d) (scikit-learn's ``check_array``). The result is
    a copy unless ``copy=False`` (for callers that neither keep nor modify it)."""
    if type(X) is np.ndarray and X.dtype is _F64 and X.ndim == 2:  # already valid?
        n, d = X.shape
        if (n or allow_empty) and d and (n_features is None or d == n_features) and _all_finite(X):
            return np.array(X) if copy else X
    try:
        X = check_array(X, dtype=np.float64, ensure_min_samples=0 if allow_empty else 1, input_name=name,
                        estimator=estimator, copy=copy)
    except (ValueError, TypeError) as err:
        raise _one_line(err) from None
    if n_features is not None and X.shape[1] != n_features:
        raise _features_error(name, X.shape[1], n_features, estimator)
    return X


def check_y(y: Any, n_samples: int, name: str = "y", x_name: str = "X") -> np.ndarray:
    """A finite float vector of shape (n_samples,); a column vector (n, 1) is raveled with
    scikit-learn's DataConversionWarning. Always a new array."""
    if type(y) is np.ndarray and y.dtype is _F64 and y.ndim == 1 and y.shape[0] == n_samples and _all_finite(y):
        return np.array(y)
    if y is None:
        raise ValueError(f"{name} is None: this estimator requires y to be passed, but the target y is None")
    try:
        y = check_array(y, dtype=np.float64, ensure_2d=False, ensure_min_samples=0, input_name=name)
        y = np.array(column_or_1d(y, warn=True), dtype=float)
    except (ValueError, TypeError) as err:
        raise _one_line(err) from None
    if y.shape[0] != n_samples:
        raise ValueError(f"{name} has {y.shape[0]} rows but {x_name} has {n_samples} (shape {y.shape})")
    return y


def check_Y(Y: Any, n_samples: int, n_outputs: Optional[int] = None, name: str = "Y", x_name: str = "X") -> np.ndarray:
    """A finite float matrix (n_samples, n_outputs); a 1-D Y is one output, (n, 1)."""
    if Y is None:
        raise ValueError(f"{name} is None: this estimator requires y to be passed, but the target y is None")
    try:
        Y = check_array(Y, dtype=np.float64, ensure_2d=False, ensure_min_samples=0, input_name=name)
    except (ValueError, TypeError) as err:
        raise _one_line(err) from None
    if Y.ndim == 1:
        Y = Y[:, None]
    if Y.ndim != 2:
        raise ValueError(f"{name} must be 1-D or 2-D (n_samples, n_outputs), got shape {Y.shape}")
    if Y.shape[0] != n_samples:
        raise ValueError(f"{name} has {Y.shape[0]} rows but {x_name} has {n_samples} (shape {Y.shape})")
    if Y.shape[1] == 0:
        raise ValueError(f"{name} has 0 outputs (shape {Y.shape})")
    if n_outputs is not None and Y.shape[1] != n_outputs:
        raise ValueError(f"{name} has {Y.shape[1]} outputs but the model has {n_outputs} (shape {Y.shape})")
    return np.array(Y)


def check_hyper(est: Any) -> None:
    """Checks of the shared hyperparameters, done in ``fit`` as scikit-learn does (the
    constructor only stores them)."""
    mi = est.max_iter
    if isinstance(mi, bool) or not isinstance(mi, (int, np.integer)) or mi < 0:
        raise ValueError(f"max_iter must be an integer >= 0 (got {mi!r})")
    tol = est.tol
    if isinstance(tol, bool) or not np.isscalar(tol) or not np.isfinite(float(tol)) or float(tol) < 0:
        raise ValueError(f"tol must be a finite number >= 0 (got {tol!r})")
    if not isinstance(est.bias, (bool, np.bool_)):
        raise ValueError(f"bias must be True or False (got {est.bias!r})")
    b0 = getattr(est, "beta_init", None)
    if b0 is not None:
        try:
            ok = np.isfinite(float(b0)) and float(b0) > 0
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"beta_init must be a finite number > 0 or None (got {b0!r})")
    c = getattr(est, "max_cosine", 1.0)
    if isinstance(c, bool) or not isinstance(c, (int, float, np.integer, np.floating)) or not 0.0 < float(c) <= 1.0:
        raise ValueError(f"max_cosine must be a number in (0, 1] (got {c!r})")
    ni = getattr(est, "n_init", 1)
    if isinstance(ni, bool) or not isinstance(ni, (int, np.integer)) or ni < 1:
        raise ValueError(f"n_init must be an integer >= 1 (got {ni!r})")
    sched = getattr(est, "beta_schedule", "converged")
    if sched not in ("converged", "reference"):
        raise ValueError(f"beta_schedule must be 'converged' or 'reference' (got {sched!r})")
