"""Q(s_t, a(u)) at one state, compiled: the objective gradient action search ascends (§5.1).

One greedy action by gradient search (:class:`sbrl.action_search.GradientSearch`) is one SCG
run of ~20 iterations over the 30 action variables — some 40 evaluations of Q(s_t, ·) and its
action gradient, each a few thousand flops. Run through numpy, the per-call overhead is 50×
the arithmetic (about 10 ms per action for chapter 5's network); here the evaluations and the
SCG loop (:func:`sbrl.optim.scg.scg_compiled`) are compiled, and whatever depends on s_t only
is computed once per state:

- **the kernel expansion** (:class:`sbrl.fa.blended.BlendedRVM`, a fitted :class:`sbrl.fa.RVM`)
  with an RBF kernel on [s, a], or a product kernel (§5.2.3) whose action factor is an RBF on
  exactly the action columns. The RBF factorises over columns,
  exp(−γ‖x̃ − x̃_n‖²) = exp(−γ‖s̃ − s̃_n‖²) exp(−γ‖ã − ã_n‖²), so with the state part
  folded into the weights, c_n = w_n k_s(s_t, s_n) (times the other factors of a product
  kernel),

      Q(s_t, a) = b + Σ_n c_n exp(−γ‖ã − ã_n‖²),
      ∂Q/∂a = −2γ Σ_n c_n exp(−γ‖ã − ã_n‖²) (ã − ã_n) ⊙ (1/σ_a)      (eq. 5.1)

  (ã = (a − centre_a)/σ_a, the kernel's standardisation of the action columns);
- **the network** (:class:`sbrl.fa.nn.MLPQNetwork`, tanh hidden layers, one linear output):
  the first layer's state part h₀ = s̃ V^(s) + v₀ is fixed, z₁ = tanh(h₀ + ã V^(a)); the
  gradient is back-propagation to the action input, w ⊙ (1 − z²) V^(a)ᵀ (§5.1.1).

Both work on SCG's unconstrained variable u through the box map of
:class:`~sbrl.action_search.GradientSearch`, a(u) = low + (high − low)(1 + sin u)/2, and
return −Q and −∂Q/∂u (SCG minimises). Their values equal the FA's ``predict`` and input
gradient to rounding (tests/test_action_search.py).

:func:`compiled_objective` returns None for any other FA or kernel; the search then runs the
numpy lockstep SCG on the FA's own ``predict`` and gradient.

The same split of the kernel at the action columns gives RV sampling (eq. 5.2) its cheap form,
:func:`factorised_scores`: the candidates are the model's own RV actions, so their action
kernel against the bases is fixed between fits and each state costs one state-kernel row.
"""

from __future__ import annotations

from typing import NamedTuple, Optional

import numpy as np
from numba import njit
from scipy.spatial.distance import cdist

from sbrl.kernels import Kernel, ProductKernel, RBFKernel
from sbrl.optim.scg import BETA_INIT, SIGMA0, scg_compiled

__all__ = ["CompiledObjective", "compiled_objective", "ascend_compiled", "q_values", "factorised_scores"]


@njit(cache=True)
def _action_of(u, low, width, high):
    """a(u) = low + width (1 + sin u)/2, inside [low, high] (rounding clipped, as numpy's path)."""
    a = low + width * (1.0 + np.sin(u)) / 2.0
    return np.minimum(np.maximum(a, low), high)


# ----- the kernel expansion ------------------------------------------------------------------------
@njit(cache=True)
def _rbf_q_at(a, p):
    """Q(s_t, a) at a raw action a."""
    c, An, centre, inv_sigma, gamma, b, low, width, high = p
    an = (a - centre) * inv_sigma
    q = b
    for n in range(len(c)):
        d2 = 0.0
        for k in range(len(an)):
            z = an[k] - An[n, k]
            d2 += z * z
        q += c[n] * np.exp(-gamma * d2)
    return q


@njit(cache=True)
def _rbf_neg_q(u, p):
    return -_rbf_q_at(_action_of(u, p[6], p[7], p[8]), p)


@njit(cache=True)
def _rbf_neg_grad(u, p):
    c, An, centre, inv_sigma, gamma, b, low, width, high = p
    a = _action_of(u, low, width, high)
    an = (a - centre) * inv_sigma
    G = np.zeros(len(an))
    for n in range(len(c)):
        d2 = 0.0
        for k in range(len(an)):
            z = an[k] - An[n, k]
            d2 += z * z
        v = c[n] * np.exp(-gamma * d2)
        for k in range(len(an)):
            G[k] += v * (an[k] - An[n, k])
    # ∂Q/∂a = −2γ G / σ_a;  ∂a/∂u = width cos(u)/2;  SCG minimises −Q
    return 2.0 * gamma * G * inv_sigma * width * np.cos(u) / 2.0


# ----- the network ---------------------------------------------------------------------------------
@njit(cache=True)
def _mlp_hidden(an, h0, Va, Ws, bs):
    """The hidden activations z_1..z_L (rows of a (L, max width) array) and the output."""
    L = len(Ws)  # Ws[l], bs[l]: the layer after hidden layer l+1 (the last is the output)
    width_max = h0.shape[0]
    for l in range(L - 1):
        width_max = max(width_max, Ws[l].shape[1])
    Z = np.zeros((L, width_max))
    z = np.tanh(h0 + np.dot(an, Va))
    Z[0, : len(z)] = z
    for l in range(L - 1):
        z = np.tanh(np.dot(z, Ws[l]) + bs[l])
        Z[l + 1, : len(z)] = z
    out = np.dot(z, Ws[L - 1])[0] + bs[L - 1][0]  # the output layer: (width, 1)
    return Z, out


@njit(cache=True)
def _mlp_q_at(a, p):
    """Q(s_t, a) at a raw action a."""
    h0, Va, Ws, bs, centre, sigma, low, width, high = p
    return _mlp_hidden((a - centre) / sigma, h0, Va, Ws, bs)[1]


@njit(cache=True)
def _mlp_neg_q(u, p):
    return -_mlp_q_at(_action_of(u, p[6], p[7], p[8]), p)


@njit(cache=True)
def _mlp_neg_grad(u, p):
    h0, Va, Ws, bs, centre, sigma, low, width, high = p
    an = (_action_of(u, low, width, high) - centre) / sigma
    Z, _ = _mlp_hidden(an, h0, Va, Ws, bs)
    L = len(Ws)
    back = Ws[L - 1][:, 0].copy()  # ∂Q/∂z_L
    for l in range(L - 1, 0, -1):  # through hidden layer l+1 to z_l
        n = Ws[l - 1].shape[1]
        delta = back * (1.0 - Z[l, :n] ** 2)
        back = np.dot(Ws[l - 1], delta)
    n = Va.shape[1]
    delta = back * (1.0 - Z[0, :n] ** 2)
    grad_a = np.dot(Va, delta) / sigma  # ∂Q/∂a: chain rule through ã = (a − centre)/σ
    return -grad_a * width * np.cos(u) / 2.0


# ----- building the objective of one state ------------------------------------------------------------
class CompiledObjective(NamedTuple):
    """−Q(s_t, a(u)) and its u-gradient, compiled ``f(u, params)``, ``g(u, params)``, and
    Q(s_t, a) at a raw action, ``q_at(a, params)``."""

    f: object
    g: object
    q_at: object
    params: tuple


def _expansion_parts(q_fa):
    """(kernel, centres, weights, intercept) of a kernel expansion Q(x) = Σ w_n k(x, x_n) + b
    (the one RVM, a fitted RVM), or None for any other FA."""
    kernel = getattr(q_fa, "kernel_", None)
    if kernel is None:
        kernel = getattr(q_fa, "kernel", None)
    rv = getattr(q_fa, "relevance_vectors_", None)
    if not isinstance(kernel, Kernel) or rv is None or not hasattr(q_fa, "coef_"):
        return None
    from sbrl.fa._base import BaseRVM
    from sbrl.fa.blended import BlendedRVM

    if not isinstance(q_fa, (BlendedRVM, BaseRVM)):  # their predict is Φ(x) w + b
        return None
    return kernel, np.asarray(rv, dtype=float), np.asarray(q_fa.coef_, dtype=float), float(q_fa.intercept_)


_last_normalised = [None, None, None]  # (relevance vectors, kernel parts, their normalisation)


def _normalised(kernel: RBFKernel, rv: np.ndarray) -> np.ndarray:
    """kernel.normalise(rv), kept while the same relevance-vector array meets the same kernel
    parameters (one search per step reads the same model until the next fit)."""
    parts = kernel.parts()
    if _last_normalised[0] is not rv or _last_normalised[1] is not parts:
        _last_normalised[:] = [rv, parts, kernel.normalise(rv)]
    return _last_normalised[2]


class StateFactor(NamedTuple):
    """k(x, x_n) = rest_n(s) · exp(−γ‖ã − ã_n‖²): the kernel split at the action columns."""

    rest: np.ndarray       # (n_states, m): the state part (and any other factors) per state and basis
    gamma: float           # γ of the action RBF
    An: np.ndarray         # (m, dim(a)): the bases' normalised actions ã_n
    centre: np.ndarray     # the action columns' standardisation ã = (a − centre) · inv_sigma
    inv_sigma: np.ndarray


def _state_factor(kernel: Kernel, states, rv, ds: int) -> Optional[StateFactor]:
    """The split of ``kernel`` at the action columns (the last len − ds) for the rows of
    ``states`` (n, ds) against the bases ``rv``: an RBF on [s, a] (it factorises over columns),
    or a product kernel whose action factor is an RBF on exactly the action columns and whose
    other factors see state columns only; else None."""
    n_in = rv.shape[1]
    states = np.atleast_2d(np.asarray(states, dtype=float))
    if isinstance(kernel, RBFKernel):
        p = kernel.parts()
        Sn = kernel.normalise(np.hstack([states, np.zeros((len(states), n_in - ds))]))[:, :ds]
        Rn = _normalised(kernel, rv)
        rest = np.exp(-p.gamma * cdist(Sn, Rn[:, :ds], "sqeuclidean"))
        centre = np.zeros(n_in - ds) if p.offset is None else p.offset[ds:]
        inv_sigma = np.ones(n_in - ds) if p.scale is None else p.scale[ds:]
        return StateFactor(rest, p.gamma, Rn[:, ds:], centre, inv_sigma)
    if isinstance(kernel, ProductKernel):
        action_cols = np.arange(ds, n_in)
        rest = np.ones((len(states), len(rv)))
        action = None
        for kern, cols in kernel._factors():
            idx = np.arange(n_in)[cols]
            if np.all(idx < ds):  # a state factor: fixed at s_t
                rest = rest * kern(states[:, idx], rv[:, idx])
            elif action is None and isinstance(kern, RBFKernel) and np.array_equal(idx, action_cols):
                action = kern
            else:
                return None
        if action is None:
            return None
        p = action.parts()
        centre = np.zeros(n_in - ds) if p.offset is None else p.offset
        inv_sigma = np.ones(n_in - ds) if p.scale is None else p.scale
        return StateFactor(rest, p.gamma, action.normalise(rv[:, ds:]), centre, inv_sigma)
    return None


_last_action_kernel = [None, None, None, None]  # (relevance vectors, kernel parts, candidates, K_a)


def factorised_scores(q_fa, states, A: np.ndarray) -> Optional[np.ndarray]:
    """Q(s_i, a_j) for every row of ``states`` (n, ds) and candidate action A[j], (n, m), by the
    kernel's split at the action columns: Q(s, a_j) = b + Σ_n w_n rest_n(s) K_a[j, n] with the
    candidates' action kernel K_a[j, n] = exp(−γ‖ã_j − ã_n‖²) computed once per model — RV
    sampling's candidates are the model's own RV actions, fixed until the next fit. Per state
    this is one state-kernel row and one (m × bases) product: "the continuous action search
    cost [is lowered] to constant time" (§5.4). Equal to ``predict`` to rounding; None where
    the FA or kernel does not split (then score by ``predict``)."""
    parts = _expansion_parts(q_fa)
    if parts is None or len(parts[1]) == 0:
        return None
    kernel, rv, w, b = parts
    ds = rv.shape[1] - A.shape[1]
    factor = _state_factor(kernel, states, rv, ds)
    if factor is None:
        return None
    key = kernel.parts() if isinstance(kernel, RBFKernel) else kernel
    cache = _last_action_kernel
    if cache[0] is not rv or cache[1] is not key or cache[2] is not A:
        An_c = (A - factor.centre) * factor.inv_sigma
        cache[:] = [rv, key, A, np.exp(-factor.gamma * cdist(An_c, factor.An, "sqeuclidean"))]
    return b + (factor.rest * w) @ cache[3].T


def compiled_objective(q_fa, state: np.ndarray, box) -> Optional[CompiledObjective]:
    """The compiled objective of gradient action search at ``state``, or None where there is
    none (another FA or kernel: the search then uses the numpy path)."""
    from sbrl.fa.nn import MLPQNetwork

    state = np.asarray(state, dtype=float).ravel()
    ds = len(state)
    box_params = (box.low, box.high - box.low, box.high)
    if isinstance(q_fa, MLPQNetwork):
        weights = getattr(q_fa, "weights_", None)
        if weights is None or len(weights) < 2 or q_fa.n_outputs_ != 1:
            return None
        sn = (state - q_fa.x_offset_[:ds]) / q_fa.x_scale_[:ds]
        V1 = weights[0]
        h0 = np.ascontiguousarray(V1[0] + sn @ V1[1:1 + ds])
        Va = np.ascontiguousarray(V1[1 + ds:])
        Ws = tuple(np.ascontiguousarray(W[1:]) for W in weights[1:])
        bs = tuple(np.ascontiguousarray(W[0]) for W in weights[1:])
        params = (h0, Va, Ws, bs, np.ascontiguousarray(q_fa.x_offset_[ds:], dtype=float),
                  np.ascontiguousarray(q_fa.x_scale_[ds:], dtype=float)) + box_params
        return CompiledObjective(_mlp_neg_q, _mlp_neg_grad, _mlp_q_at, params)
    parts = _expansion_parts(q_fa)
    if parts is None or len(parts[1]) == 0:
        return None
    kernel, rv, w, b = parts
    factor = _state_factor(kernel, state[None], rv, ds)
    if factor is None:
        return None
    params = (np.ascontiguousarray(w * factor.rest[0]), np.ascontiguousarray(factor.An, dtype=float),
              np.ascontiguousarray(factor.centre, dtype=float), np.ascontiguousarray(factor.inv_sigma, dtype=float),
              float(factor.gamma), b) + box_params
    return CompiledObjective(_rbf_neg_q, _rbf_neg_grad, _rbf_q_at, params)


@njit
def _q_rows(q_at, A, params):
    out = np.empty(A.shape[0])
    for i in range(A.shape[0]):
        out[i] = q_at(A[i], params)
    return out


@njit
def _ascend_rows(f, g, q_at, A0, params, max_iter, face_margin):
    """SCG from each start A0[i] (raw actions in the box): u₀ = arcsin(2(a₀ − low)/width − 1)
    (a start on a face moved inwards by ``face_margin`` of the width), the end a(u), and of
    end and start the better (its Q)."""
    low, width, high = params[6], params[7], params[8]
    A = np.empty_like(A0)
    q = np.empty(A0.shape[0])
    for i in range(A0.shape[0]):
        a0 = np.minimum(np.maximum(A0[i], low), high)
        z0 = np.minimum(np.maximum(2.0 * (a0 - low) / width - 1.0, -1.0 + 2 * face_margin), 1.0 - 2 * face_margin)
        u, fu, _, _ = scg_compiled(f, g, np.arcsin(z0), params, max_iter, 1e-8, 1e-8, SIGMA0, BETA_INIT)
        q0 = q_at(a0, params)
        if q0 >= -fu:
            A[i], q[i] = a0, q0
        else:
            A[i], q[i] = _action_of(u, low, width, high), -fu
    return A, q


def ascend_compiled(objective: CompiledObjective, A0: np.ndarray, max_iter: int, face_margin: float):
    """SCG ascents of Q(s_t, a(u)) from each row of A0 (k, dim(a)): ``(A (k, dim(a)), q (k,))``,
    each the better of end point and start — :class:`~sbrl.action_search.GradientSearch`'s
    ascent (:func:`sbrl.optim.scg.scg`'s default tolerances), compiled."""
    return _ascend_rows(objective.f, objective.g, objective.q_at, np.ascontiguousarray(A0, dtype=float),
                        objective.params, int(max_iter), float(face_margin))


def q_values(objective: CompiledObjective, A: np.ndarray) -> np.ndarray:
    """Q(s_t, a) for every row of A (k, dim(a)), compiled."""
    return _q_rows(objective.q_at, np.ascontiguousarray(A, dtype=float), objective.params)
