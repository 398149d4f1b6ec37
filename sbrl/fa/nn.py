"""Multilayer perceptron Q function for neural fitted Q (the dissertation's "NN" baseline).

The network (Ch. 4.2, 5.1.1, 6.1, 6.3): inputs x = [s, a] normalised from known bounds,
``len(hidden)`` layers of tanh units, a linear output layer.  With weights V_l (hidden
layer l, first row the bias) and W (output layer)::

    z_0 = x̃,   z_l = tanh([1, z_{l-1}] V_l),   Q(x) = [1, z_L] W

It is trained on the mean squared Bellman error of a mini-batch,
E(w) = ½ · mean((Q(x_n) − t_n)²), by a *few* iterations of Møller's scaled conjugate
gradient (:func:`sbrl.optim.scg.scg`): 20 for mountain car, 80 for pole balancing.  The few
iterations are deliberate: neural fitted Q trains the same network on every new mini-batch
(the weights persist between :meth:`MLPQNetwork.fit` calls, "warm start"), and fitting each
batch to convergence would overfit it.

:meth:`MLPQNetwork.input_gradient` returns ∂Q/∂x by back-propagation to the input, used for
continuous-action search (Sec. 5.1.1; Lee & Anderson 2014, ref. [57])::

    ∂Q/∂a = wᵀ ⊙ (1 − z²) v^(a)ᵀ      (one hidden layer; the chain rule for more)

Input normalisation.  With ``bounds=(lower, upper)`` the inputs are mapped linearly to
[−1, 1]: x̃ = 2(x − lower)/(upper − lower) − 1.  Without bounds they are z-scored with the
mean and standard deviation of the data of the *first* ``fit`` (kept thereafter, so a warm
start sees the same scaling).  Targets are not scaled (Q values keep their units, so the
same weights stay meaningful across mini-batches).

Initialisation: "scaled uniform" — every weight of a layer with ``n_in`` inputs, bias
included, is drawn from U(−1/√(n_in+1), 1/√(n_in+1)), as in Anderson's neural-network code.
"""

from __future__ import annotations

import json
import numbers

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin

from sbrl.optim.scg import scg

__all__ = ["MLPQNetwork"]


def _as_2d(X, name="X"):
    X = np.asarray(X, dtype=float)
    if X.ndim == 1:
        X = X[None, :]
    if X.ndim != 2:
        raise ValueError(f"{name} must be 1-D or 2-D, got shape {X.shape}")
    return X


class MLPQNetwork(RegressorMixin, BaseEstimator):
    """Tanh MLP regressor trained by scaled conjugate gradient, with warm starts.

    Parameters
    ----------
    hidden : tuple of int
        Units per hidden layer, e.g. ``(20, 20)`` (mountain car) or ``(10, 10)`` (pole).
        ``()`` gives a linear model.
    scg_iterations : int
        SCG iterations per :meth:`fit` call (dissertation: 20 mountain car, 80 pole).
    bounds : (array_like, array_like) or None
        ``(lower, upper)`` of each input, for the normalisation to [−1, 1].  None: z-score
        with the statistics of the first ``fit``.
    warm_start : bool
        If True (default), ``fit`` continues from the current weights; if False it
        re-initialises them first.
    random_state : int, numpy.random.Generator or None
        Source of the initial weights (drawn at the first ``fit``, or at every ``fit`` when
        ``warm_start`` is False).
    x_tol, f_tol : float
        SCG's precision stopping rule (usually the iteration limit binds first).

    Attributes
    ----------
    weights_ : list of ndarray
        ``[V_1, ..., V_L, W]``; each of shape (1 + n_in, n_out), bias in row 0.
    n_features_in_ : int
    n_outputs_ : int
    x_offset_, x_scale_ : ndarray
        Normalisation, x̃ = (x − x_offset_) / x_scale_.
    loss_history_ : list of float
        E(w) over the SCG iterations of the last ``fit``.
    n_iter_ : int
        SCG iterations of the last ``fit``.
    """

    def __init__(self, hidden=(20, 20), scg_iterations=20, bounds=None, warm_start=True,
                 random_state=None, x_tol=1e-8, f_tol=1e-8):
        self.hidden = hidden
        self.scg_iterations = scg_iterations
        self.bounds = bounds
        self.warm_start = warm_start
        self.random_state = random_state
        self.x_tol = x_tol
        self.f_tol = f_tol

    # ------------------------------------------------------------------ set-up
    def _validate(self):
        hidden = tuple(self.hidden)
        if any(not isinstance(h, numbers.Integral) or h < 1 for h in hidden):
            raise ValueError(f"hidden must be a tuple of positive integers, got {self.hidden!r}")
        if (not isinstance(self.scg_iterations, numbers.Integral)
                or self.scg_iterations < 0):
            raise ValueError(
                f"scg_iterations must be a non-negative integer, got {self.scg_iterations!r}")
        if not self.x_tol >= 0:
            raise ValueError(f"x_tol must be >= 0, got {self.x_tol!r}")
        if not self.f_tol >= 0:
            raise ValueError(f"f_tol must be >= 0, got {self.f_tol!r}")
        return hidden

    def _rng(self):
        # An int seed gives the same initial weights at every (re)initialisation, as in
        # scikit-learn; a Generator is drawn from (and advanced).
        rs = self.random_state
        return rs if isinstance(rs, np.random.Generator) else np.random.default_rng(rs)

    def _set_normalisation(self, X):
        d = X.shape[1]
        if self.bounds is not None:
            lower, upper = (np.broadcast_to(np.asarray(b, dtype=float), (d,)) for b in self.bounds)
            span = upper - lower
            if np.any(~np.isfinite(span)) or np.any(span <= 0):
                raise ValueError("bounds must be finite with upper > lower for every input")
            # x̃ = 2(x − lower)/(upper − lower) − 1 = (x − centre) / half-span
            self.x_offset_ = (lower + upper) / 2.0
            self.x_scale_ = span / 2.0
        else:
            self.x_offset_ = X.mean(axis=0)
            std = X.std(axis=0)
            self.x_scale_ = np.where(std > 0, std, 1.0)

    def _initialise(self, n_in, n_out):
        hidden = self._validate()
        rng = self._rng()
        sizes = (n_in, *hidden, n_out)
        self.weights_ = []
        for a, b in zip(sizes[:-1], sizes[1:]):
            r = 1.0 / np.sqrt(a + 1.0)
            self.weights_.append(rng.uniform(-r, r, size=(a + 1, b)))
        self.n_features_in_ = n_in
        self.n_outputs_ = n_out

    # ------------------------------------------------------------ flat weights
    def get_weights(self):
        """All weights as one flat vector (the vector SCG optimises)."""
        return np.concatenate([w.ravel() for w in self.weights_])

    def set_weights(self, w):
        """Set the weights from a flat vector of length ``len(get_weights())``."""
        w = np.asarray(w, dtype=float).ravel()
        n = sum(v.size for v in self.weights_)
        if w.size != n:
            raise ValueError(f"w must have {n} entries, got {w.size}")
        self.weights_ = self._unpack(w)
        return self

    def _unpack(self, w):
        out, i = [], 0
        for v in self.weights_:
            out.append(w[i:i + v.size].reshape(v.shape))
            i += v.size
        return out

    # --------------------------------------------------------- forward/backward
    def _normalise(self, X):
        return (X - self.x_offset_) / self.x_scale_

    @staticmethod
    def _forward(weights, Xn):
        """Hidden activations z_0..z_L and the output."""
        Z = [Xn]
        for V in weights[:-1]:
            Z.append(np.tanh(Z[-1] @ V[1:] + V[0]))
        W = weights[-1]
        return Z, Z[-1] @ W[1:] + W[0]

    @staticmethod
    def _backward(weights, Z, dY):
        """Gradients of Σ dY·Y wrt every weight matrix, and wrt the (normalised) input."""
        grads = [None] * len(weights)
        delta = dY  # ∂E/∂(pre-activation) of the current layer, linear output first
        for l in range(len(weights) - 1, -1, -1):
            Zin = Z[l]
            grads[l] = np.vstack([delta.sum(axis=0), Zin.T @ delta])
            back = delta @ weights[l][1:].T  # ∂E/∂z_{l}
            if l > 0:
                delta = back * (1.0 - Zin ** 2)  # tanh'(a) = 1 − tanh²(a)
        return grads, back

    def _loss_grad(self, w, Xn, T):
        weights = self._unpack(w)
        Z, Y = self._forward(weights, Xn)
        R = Y - T
        n = R.size
        loss = 0.5 * float(np.sum(R ** 2)) / n
        grads, _ = self._backward(weights, Z, R / n)
        return loss, np.concatenate([g.ravel() for g in grads])

    def _check_fitted(self):
        if not hasattr(self, "weights_"):
            raise RuntimeError("MLPQNetwork is not fitted yet; call fit first")

    def _prepare_xy(self, X, y):
        X = _as_2d(X)
        T = np.asarray(y, dtype=float)
        if T.ndim == 1:
            T = T[:, None]
        if T.ndim != 2 or T.shape[0] != X.shape[0]:
            raise ValueError(f"y must have {X.shape[0]} rows, got shape {np.shape(y)}")
        return X, T

    # --------------------------------------------------------------- public API
    def fit(self, X, y):
        """Run ``scg_iterations`` SCG iterations on E(w) = ½·mean((Q(X) − y)²).

        Continues from the current weights when ``warm_start`` is True and the network has
        been fitted before (with the same input/output sizes).
        """
        self._validate()
        X, T = self._prepare_xy(X, y)
        fresh = (not self.warm_start or not hasattr(self, "weights_")
                 or self.n_features_in_ != X.shape[1] or self.n_outputs_ != T.shape[1])
        if fresh:
            self._set_normalisation(X)
            self._initialise(X.shape[1], T.shape[1])
        Xn = self._normalise(X)

        cache = {}

        def value_and_grad(w):
            key = w.tobytes()
            if cache.get("key") != key:
                cache["key"] = key
                cache["vg"] = self._loss_grad(w, Xn, T)
            return cache["vg"]

        res = scg(lambda w: value_and_grad(w)[0], lambda w: value_and_grad(w)[1],
                  self.get_weights(), max_iter=self.scg_iterations,
                  x_tol=self.x_tol, f_tol=self.f_tol)
        self.set_weights(res.x)
        self.loss_history_ = res.history
        self.n_iter_ = res.n_iter
        return self

    def predict(self, X):
        """Q(X): shape (n,) for a single output, (n, n_outputs) otherwise."""
        self._check_fitted()
        X = _as_2d(X)
        _, Y = self._forward(self.weights_, self._normalise(X))
        return Y[:, 0] if self.n_outputs_ == 1 else Y

    def input_gradient(self, X):
        """∂Q/∂x at each row of X, in the units of x (back-propagation to the input).

        Returns shape (n, n_features) for a single output, (n, n_outputs, n_features)
        otherwise.
        """
        self._check_fitted()
        X = _as_2d(X)
        Z, _ = self._forward(self.weights_, self._normalise(X))
        n, k = X.shape[0], self.n_outputs_
        G = np.empty((n, k, X.shape[1]))
        for j in range(k):
            dY = np.zeros((n, k))
            dY[:, j] = 1.0
            _, back = self._backward(self.weights_, Z, dY)
            G[:, j, :] = back / self.x_scale_  # chain rule through x̃ = (x − offset)/scale
        return G[:, 0, :] if k == 1 else G

    def loss(self, X, y):
        """E(w) = ½·mean((Q(X) − y)²) at the current weights."""
        self._check_fitted()
        X, T = self._prepare_xy(X, y)
        return self._loss_grad(self.get_weights(), self._normalise(X), T)[0]

    def loss_gradient(self, X, y):
        """∂E/∂w at the current weights, flat, in the order of :meth:`get_weights`."""
        self._check_fitted()
        X, T = self._prepare_xy(X, y)
        return self._loss_grad(self.get_weights(), self._normalise(X), T)[1]

    # ------------------------------------------------------------- persistence
    def save_npz(self, path):
        """Save to a plain ``.npz`` (no pickle): ``__class__``, the hyperparameters as JSON
        in ``__params__``, and the normalisation and weights as arrays."""
        self._check_fitted()
        params = _jsonable(self.get_params(deep=False))
        if not isinstance(self.random_state, (numbers.Integral, type(None))):
            params["random_state"] = None  # a Generator is not serialisable
        arrays = {f"weight_{i}": w for i, w in enumerate(self.weights_)}
        np.savez(path, __class__=np.array(type(self).__name__),
                 __params__=np.array(json.dumps(params)),
                 x_offset=self.x_offset_, x_scale=self.x_scale_,
                 n_layers=np.int64(len(self.weights_)), **arrays)

    @classmethod
    def load_npz(cls, path):
        """Rebuild a network saved by :meth:`save_npz`."""
        with np.load(path, allow_pickle=False) as z:
            if str(z["__class__"]) != cls.__name__:
                raise ValueError(f"{path} holds a {z['__class__']} snapshot, not {cls.__name__}")
            params = json.loads(str(z["__params__"]))
            params["hidden"] = tuple(params["hidden"])
            net = cls(**params)
            net.weights_ = [z[f"weight_{i}"].copy() for i in range(int(z["n_layers"]))]
            net.x_offset_ = z["x_offset"].copy()
            net.x_scale_ = z["x_scale"].copy()
        net.n_features_in_ = net.weights_[0].shape[0] - 1
        net.n_outputs_ = net.weights_[-1].shape[1]
        return net


def _jsonable(value):
    """numpy arrays/scalars and tuples → plain lists/floats, for the JSON of ``__params__``."""
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (str, bytes)) or value is None:
        return value
    if hasattr(value, "items"):  # e.g. OmegaConf DictConfig
        return {str(k): _jsonable(v) for k, v in value.items()}
    if hasattr(value, "__iter__"):  # lists, tuples, OmegaConf ListConfig
        return [_jsonable(v) for v in value]
    return value
