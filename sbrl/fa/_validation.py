"""Input checks shared by every estimator in :mod:`sbrl.fa`.

Each check raises ``ValueError`` with a one-line message that names the argument and, where
relevant, the shapes, e.g. ``"X contains NaN or inf"`` or
``"y has 99 rows but X has 100 (shape (99,))"``. The wording of the shape messages
follows scikit-learn's (so its estimator checks recognise them).
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Optional

import numpy as np
from sklearn.exceptions import DataConversionWarning

_F64 = np.dtype(np.float64)


def _all_finite(a: np.ndarray) -> bool:
    """np.isfinite(a).all(), faster for the few-element arrays of online use."""
    if a.size <= 64:
        return all(map(math.isfinite, a.ravel().tolist()))
    return bool(np.isfinite(a).all())


def _as_float(a: Any, name: str) -> np.ndarray:
    if a is None:
        raise ValueError(f"{name} is None; this estimator requires {name} to be passed, but the target {name} is None"
                         if name.lower().startswith("y") else f"{name} is None")
    if hasattr(a, "toarray") or type(a).__module__.startswith("scipy.sparse"):
        raise ValueError(f"{name} is a sparse matrix; sparse input is not supported (use {name}.toarray())")
    arr = np.asarray(a)
    if np.iscomplexobj(arr):
        raise ValueError(f"{name} has complex values: Complex data not supported")
    try:
        return np.array(arr, dtype=float)  # a copy: callers may keep it
    except ValueError as e:
        raise ValueError(f"{name} must be numeric: {e}") from None
    except TypeError as e:  # e.g. an object array holding a dict: numpy's own message
        raise TypeError(f"{name} must be numeric: {e}") from None


def check_X(
    X: Any,
    name: str = "X",
    n_features: Optional[int] = None,
    allow_empty: bool = False,
    estimator: Any = None,
    copy: bool = True,
) -> np.ndarray:
    """A finite float array of shape (n, d); 1-D input is refused, as in scikit-learn.

    The result is a copy unless ``copy=False`` (for callers that neither keep nor modify
    it), in which case a valid float64 ndarray is returned as is."""
    if type(X) is np.ndarray and X.dtype is _F64 and X.ndim == 2:  # fast path: valid already?
        n, d = X.shape
        if (n or allow_empty) and d and (n_features is None or d == n_features) and _all_finite(X):
            return np.array(X) if copy else X
    X = _as_float(X, name)
    if X.ndim != 2:
        raise ValueError(
            f"{name} must be 2-D (n_samples, n_features), got shape {X.shape}. "
            f"Reshape your data, e.g. {name}.reshape(-1, 1) for a single feature."
        )
    if X.shape[0] == 0 and not allow_empty:
        raise ValueError(f"{name} is empty: 0 sample(s) (shape={X.shape}) while a minimum of 1 is required.")
    if X.shape[1] == 0:
        raise ValueError(f"{name} has 0 feature(s) (shape={X.shape}) while a minimum of 1 is required.")
    if not np.all(np.isfinite(X)):
        raise ValueError(f"{name} contains NaN or inf (shape {X.shape})")
    if n_features is not None and X.shape[1] != n_features:
        who = type(estimator).__name__ if estimator is not None else "the model"
        raise ValueError(f"{name} has {X.shape[1]} features, but {who} is expecting {n_features} features as input.")
    return X


def check_y(y: Any, n_samples: int, name: str = "y", x_name: str = "X") -> np.ndarray:
    """A finite float vector of shape (n_samples,). A column vector (n, 1) is accepted with
    a DataConversionWarning, as in scikit-learn. Always a new array."""
    if type(y) is np.ndarray and y.dtype is _F64 and y.ndim == 1:  # fast paths: valid already?
        if y.shape[0] == n_samples and _all_finite(y):
            return np.array(y)
    elif type(y) is list and len(y) == n_samples and all(isinstance(v, float) for v in y):
        arr = np.array(y, dtype=float)
        if _all_finite(arr):
            return arr
    y = _as_float(y, name)
    if y.ndim == 2 and y.shape[1] == 1:
        warnings.warn(
            f"A column-vector {name} was passed when a 1d array was expected; it is raveled to shape ({y.shape[0]},).",
            DataConversionWarning,
            stacklevel=3,
        )
        y = y.ravel()
    if y.ndim != 1:
        raise ValueError(f"{name} must be 1-D (n_samples,), got shape {y.shape}")
    if y.shape[0] != n_samples:
        raise ValueError(f"{name} has {y.shape[0]} rows but {x_name} has {n_samples} (shape {y.shape})")
    if not np.all(np.isfinite(y)):
        raise ValueError(f"{name} contains NaN or inf (shape {y.shape})")
    return y


def check_Y(Y: Any, n_samples: int, n_outputs: Optional[int] = None, name: str = "Y", x_name: str = "X") -> np.ndarray:
    """A finite float matrix of shape (n_samples, n_outputs)."""
    Y = _as_float(Y, name)
    if Y.ndim != 2:
        raise ValueError(f"{name} must be 2-D (n_samples, n_outputs), got shape {Y.shape}")
    if Y.shape[0] != n_samples:
        raise ValueError(f"{name} has {Y.shape[0]} rows but {x_name} has {n_samples} (shape {Y.shape})")
    if Y.shape[1] == 0:
        raise ValueError(f"{name} has 0 outputs (shape {Y.shape})")
    if n_outputs is not None and Y.shape[1] != n_outputs:
        raise ValueError(f"{name} has {Y.shape[1]} outputs but the model has {n_outputs} (shape {Y.shape})")
    if not np.all(np.isfinite(Y)):
        raise ValueError(f"{name} contains NaN or inf (shape {Y.shape})")
    return Y


def check_hyper(est: Any) -> None:
    """Checks of the shared hyperparameters (``max_iter``, ``tol``, ``bias``), done in
    ``fit`` as scikit-learn does (the constructor only stores them)."""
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
