"""Scaled conjugate gradient (Møller 1993).

M. F. Møller, "A scaled conjugate gradient algorithm for fast supervised learning",
Neural Networks 6(4):525-533, 1993 -- reference [92] of the dissertation, used there to
train the neural-network Q functions (Ch. 4, 6) and to search continuous actions by
back-propagating to the action input (Sec. 5.1.1).

SCG is a conjugate-gradient method that replaces the line search by a single
Levenberg-Marquardt-like step.  At the current point ``x`` with gradient ``g`` and search
direction ``d`` it

1. estimates the curvature along ``d`` by a finite difference of gradients
   (Møller step 2)::

       σ = σ0 / |d|,     s = (∇f(x + σ d) − ∇f(x)) / σ,     θ = dᵀ s  (≈ dᵀ H d)

2. regularises it with the scale β (Møller's λ):  δ = θ + β |d|².  If δ ≤ 0 the Hessian is
   not positive definite along ``d``; β is raised until it is (Møller step 4, in the
   simplified form of Nabney's Netlab ``scg.m``)::

       δ ← β |d|²,     β ← β − θ / |d|²

3. takes the step  α = −μ / δ  with  μ = dᵀ g  (Møller step 5),
4. compares the actual with the predicted decrease (Møller step 6)::

       Δ = 2 (f(x + α d) − f(x)) / (α μ)

   and accepts the step iff Δ ≥ 0 (the function did not increase),
5. adapts the scale: Δ < 0.25 → β ← 4β (trust the quadratic model less);
   Δ > 0.75 → β ← β/2 (Møller steps 7-8), keeping β within [β_min, β_max],
6. builds the next direction by Polak-Ribière, d ← γ d − g_new with
   γ = (g_new − g_old)ᵀ g_new / (−μ) (Møller step 9), restarting with d = −g every
   ``n_vars`` successful steps.

Iteration stops when an accepted step changes every coordinate by less than ``x_tol``
*and* the function by less than ``f_tol`` (Netlab's stopping rule), when the gradient
vanishes, or after ``max_iter`` iterations.  Each iteration costs one function evaluation
and (when the previous step was accepted) two gradient evaluations.

scipy has no SCG; this is our own implementation following the equations above.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from numba import njit

__all__ = ["SCGResult", "scg", "SCGBatchResult", "scg_batch", "scg_compiled"]

# Defaults used by Netlab and by Anderson's Python port of Møller's SCG.
SIGMA0 = 1.0e-6  # finite-difference step for the curvature estimate (Møller's σ)
BETA_INIT = 1.0e-6  # initial scale β (Møller's λ_1)
BETA_MIN = 1.0e-15
BETA_MAX = 1.0e20


@dataclass
class SCGResult:
    """Outcome of :func:`scg`.

    Attributes
    ----------
    x : ndarray
        Best point found (the last accepted one).
    f : float
        ``f(x)``.
    n_iter : int
        Iterations performed (accepted and rejected steps).
    n_fev : int
        Function evaluations (including the one at ``x0``).
    n_gev : int
        Gradient evaluations (including the one at ``x0``).
    converged : bool
        True if stopped by the ``x_tol``/``f_tol`` test or a vanishing gradient / direction,
        False if ``max_iter`` was reached.
    history : list of float
        ``f`` at the current point: ``history[0] = f(x0)``, then one entry per iteration.
        Non-increasing, since only steps that do not increase ``f`` are accepted.
    message : str
        Why the iteration stopped.
    """

    x: np.ndarray
    f: float
    n_iter: int
    n_fev: int
    n_gev: int
    converged: bool
    history: list[float] = field(default_factory=list)
    message: str = ""


def _check_args(max_iter, x_tol, f_tol, sigma0, beta) -> None:
    if int(max_iter) != max_iter or max_iter < 0:
        raise ValueError(f"max_iter must be a non-negative integer, got {max_iter!r}")
    if not x_tol >= 0:
        raise ValueError(f"x_tol must be >= 0, got {x_tol!r}")
    if not f_tol >= 0:
        raise ValueError(f"f_tol must be >= 0, got {f_tol!r}")
    if not sigma0 > 0:
        raise ValueError(f"sigma0 must be > 0, got {sigma0!r}")
    if not beta > 0:
        raise ValueError(f"beta must be > 0, got {beta!r}")


def scg(
    f: Callable[[np.ndarray], float],
    grad: Callable[[np.ndarray], np.ndarray],
    x0,
    max_iter: int = 100,
    x_tol: float = 1e-8,
    f_tol: float = 1e-8,
    sigma0: float = SIGMA0,
    beta: float = BETA_INIT,
) -> SCGResult:
    """Minimise ``f`` by Møller's scaled conjugate gradient.

    Parameters
    ----------
    f : callable
        ``f(x) -> float``, the objective.
    grad : callable
        ``grad(x) -> ndarray`` of the same shape as ``x``, the gradient of ``f``.
    x0 : array_like
        Starting point (any shape; it is flattened internally, ``x`` is returned in the same
        shape).
    max_iter : int
        Maximum number of iterations (each is one attempted step).
    x_tol, f_tol : float
        Stop when an accepted step has ``max |α d| < x_tol`` and ``|f_new − f_old| < f_tol``.
    sigma0 : float
        Finite-difference scale for the curvature estimate, σ = σ0 / |d|.
    beta : float
        Initial scale β (Møller's λ), clipped to [1e-15, 1e20] thereafter.

    Returns
    -------
    SCGResult
    """
    _check_args(max_iter, x_tol, f_tol, sigma0, beta)

    x0 = np.asarray(x0, dtype=float)
    shape = x0.shape

    # One problem is the n = 1 case of scg_batch (bit for bit the same arithmetic).
    def f1(X, rows):
        return np.array([float(f(X[0].reshape(shape)))])

    def g1(X, rows):
        return np.asarray(grad(X[0].reshape(shape)), dtype=float).reshape(1, -1)

    r = scg_batch(f1, g1, x0.reshape(1, -1), max_iter=max_iter, x_tol=x_tol, f_tol=f_tol,
                  sigma0=sigma0, beta=beta)
    n_iter = int(r.n_iter[0])
    return SCGResult(r.x[0].reshape(shape), float(r.f[0]), n_iter, int(r.n_fev[0]), int(r.n_gev[0]),
                     bool(r.converged[0]), r.history[0, : n_iter + 1].tolist(), r.message[0])


# ----- n independent problems in lockstep ------------------------------------------------------------
@dataclass
class SCGBatchResult:
    """Outcome of :func:`scg_batch`: per problem (row), what :class:`SCGResult` holds for one.

    Attributes
    ----------
    x : ndarray (n, d)
        Each problem's best point (its last accepted one).
    f : ndarray (n,)
    n_iter, n_fev, n_gev : ndarray (n,) of int
        Per-problem counts, as :func:`scg` counts them for that problem alone.
    converged : ndarray (n,) of bool
    history : ndarray (n, max_iter + 1)
        Row i is problem i's ``SCGResult.history``, padded with NaN after its ``n_iter + 1``
        entries.
    message : list of str
    n_calls : int
        Calls of ``f`` plus calls of ``grad`` (each over the rows then active).
    """

    x: np.ndarray
    f: np.ndarray
    n_iter: np.ndarray
    n_fev: np.ndarray
    n_gev: np.ndarray
    converged: np.ndarray
    history: np.ndarray
    message: list
    n_calls: int = 0


def _rowdot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """aᵢᵀbᵢ per row, each by the same ``dot`` kernel as :func:`scg`'s ``a @ b`` (a stacked
    matmul of 1 × d by d × 1; ``einsum`` or ``(a * b).sum(1)`` sum in another order)."""
    return np.matmul(a[:, None, :], b[:, :, None]).reshape(len(a))


def scg_batch(
    f: Callable[[np.ndarray, np.ndarray], np.ndarray],
    grad: Callable[[np.ndarray, np.ndarray], np.ndarray],
    x0,
    max_iter: int = 100,
    x_tol: float = 1e-8,
    f_tol: float = 1e-8,
    sigma0: float = SIGMA0,
    beta: float = BETA_INIT,
) -> SCGBatchResult:
    """Minimise n independent objectives by :func:`scg`, in lockstep.

    Row i of ``x0`` (n, d) starts problem i. Every per-problem scalar of :func:`scg` — μ, κ,
    σ, θ, δ, β, α, Δ, the success flag, the restart counter, the stop flag — is an array of n,
    and each SCG phase evaluates ``f`` or ``grad`` once for all the problems it concerns:

    f : callable
        ``f(X, rows) -> (len(rows),)``: objective ``rows[j]`` at the point ``X[j]``.
    grad : callable
        ``grad(X, rows) -> (len(rows), d)``: the gradients likewise.

    ``rows`` is an increasing index array; a problem that has stopped is not evaluated again
    (its state is frozen). Per problem the arithmetic is :func:`scg`'s, step for step (the
    same branches, in the same order, the inner products by the same ``dot``), so with ``f``
    and ``grad`` that give each row the bits a one-row call gives, the results are those of
    n separate :func:`scg` runs exactly; a batched FA evaluation may round differently. (Where a
    branch test sits at rounding level — Δ ≥ 0 for a step that changes f by ~1 ulp — the two
    may take different branches; they then differ in steps that change f by ~1 ulp.)
    Arguments as :func:`scg`; ``max_iter`` bounds every problem's iterations.
    """
    _check_args(max_iter, x_tol, f_tol, sigma0, beta)
    x = np.array(x0, dtype=float)
    if x.ndim != 2:
        raise ValueError(f"x0 must be 2-D (n problems, d variables), got shape {x.shape}")
    n, n_vars = x.shape
    every = np.arange(n)

    f_old = np.asarray(f(x, every), dtype=float).reshape(n)
    g_new = np.asarray(grad(x, every), dtype=float).reshape(n, n_vars)
    n_calls = 2
    n_fev, n_gev, n_iter = np.ones(n, int), np.ones(n, int), np.zeros(n, int)
    history = np.full((n, max_iter + 1), np.nan)
    history[:, 0] = f_old
    converged = np.zeros(n, bool)
    if n_vars == 0 or max_iter == 0 or n == 0:
        msg = "max_iter reached" if max_iter == 0 else "no variables"
        return SCGBatchResult(x, f_old, n_iter, n_fev, n_gev, converged, history, [msg] * n, n_calls)

    g_old = g_new.copy()
    d = -g_new  # initial search directions: steepest descent
    success = np.ones(n, bool)
    n_success = np.zeros(n, int)
    beta = np.full(n, float(np.clip(beta, BETA_MIN, BETA_MAX)))
    eps = np.finfo(float).eps
    mu, kappa, theta = np.zeros(n), np.zeros(n), np.zeros(n)
    message = ["max_iter reached"] * n
    running = np.ones(n, bool)  # not yet stopped

    def stop(rows, why):
        converged[rows] = True
        running[rows] = False
        for i in rows:
            message[i] = why

    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for _ in range(max_iter):
            act = np.flatnonzero(running)
            if len(act) == 0:
                break
            n_iter[act] += 1

            # Curvature along d, only after a successful step (Møller step 2).
            s = act[success[act]]
            if len(s):
                mu[s] = _rowdot(d[s], g_new[s])  # μ = dᵀg
                lost = s[mu[s] >= 0.0]  # lost descent: restart with steepest descent
                d[lost] = -g_new[lost]
                mu[lost] = _rowdot(d[lost], g_new[lost])
                kappa[s] = _rowdot(d[s], d[s])  # |d|²
                gone = s[kappa[s] < eps]
                if len(gone):
                    stop(gone, "search direction vanished")
                    n_iter[gone] -= 1
                    s = s[kappa[s] >= eps]
                    act = np.flatnonzero(running)
                if len(s):
                    sigma = sigma0 / np.sqrt(kappa[s])
                    g_plus = np.asarray(grad(x[s] + sigma[:, None] * d[s], s), dtype=float)
                    n_calls += 1
                    n_gev[s] += 1
                    theta[s] = _rowdot(d[s], g_plus - g_new[s]) / sigma  # θ ≈ dᵀ H d
            if len(act) == 0:
                break

            # δ = θ + β|d|² (Møller step 3), made positive (step 4); α = −μ/δ (step 5).
            delta = theta[act] + beta[act] * kappa[act]
            neg = delta <= 0.0
            delta[neg] = (beta[act] * kappa[act])[neg]
            beta[act[neg]] = beta[act[neg]] - theta[act[neg]] / kappa[act[neg]]
            alpha = -mu[act] / delta

            # Comparison ratio Δ (Møller step 6).
            step = alpha[:, None] * d[act]
            x_new = x[act] + step
            f_new = np.asarray(f(x_new, act), dtype=float).reshape(len(act))
            n_calls += 1
            n_fev[act] += 1
            Delta = 2.0 * (f_new - f_old[act]) / (alpha * mu[act])

            ok = (Delta >= 0.0) & np.isfinite(f_new)
            success[act] = ok
            acc = act[ok]
            n_success[acc] += 1
            f_change = f_new[ok] - f_old[acc]
            x[acc] = x_new[ok]
            history[act, n_iter[act]] = np.where(ok, f_new, f_old[act])
            f_old[acc] = f_new[ok]
            small = (np.max(np.abs(step[ok]), axis=1, initial=0.0) < x_tol) & (np.abs(f_change) < f_tol)
            stop(acc[small], "x_tol and f_tol satisfied")
            more = acc[~small]
            if len(more):
                g_old[more] = g_new[more]
                g_new[more] = np.asarray(grad(x[more], more), dtype=float)
                n_calls += 1
                n_gev[more] += 1
                stop(more[_rowdot(g_new[more], g_new[more]) == 0.0], "gradient vanished")

            # Adapt the scale (Møller steps 7-8), for the problems still running.
            keep = running[act]
            act, Delta = act[keep], Delta[keep]
            low, high = act[Delta < 0.25], act[Delta > 0.75]
            beta[low] = np.minimum(4.0 * beta[low], BETA_MAX)
            beta[high] = np.maximum(0.5 * beta[high], BETA_MIN)

            # New directions (Møller step 9): restart every n_vars successes, else Polak-Ribière.
            restart = n_success[act] == n_vars
            r = act[restart]
            d[r] = -g_new[r]
            n_success[r] = 0
            pr = act[~restart & success[act]]
            gamma = _rowdot(g_new[pr] - g_old[pr], g_new[pr]) / (-mu[pr])
            d[pr] = gamma[:, None] * d[pr] - g_new[pr]

    return SCGBatchResult(x, f_old, n_iter, n_fev, n_gev, converged, history, message, n_calls)


# ----- one problem, compiled ---------------------------------------------------------------------------
@njit
def scg_compiled(f, g, x0, args, max_iter, x_tol, f_tol, sigma0, beta):
    """:func:`scg` for one problem, compiled by numba, for an objective that is compiled too.

    ``f(x, args) -> float`` and ``g(x, args) -> (d,)`` are numba functions (first-class
    function arguments: numba compiles this loop once per pair in each process, and cannot
    cache it on disk); ``args`` is any tuple they read. Returns ``(x, f(x), n_iter,
    converged)``. The iteration is :func:`scg_batch`'s for one row, branch for branch and in
    the same order (Møller's steps as in the module docstring); the inner products are numba's
    ``np.dot``, so the results equal :func:`scg`'s to rounding (tests/test_scg.py). Arguments
    are not checked here (:func:`_check_args` is the caller's).

    Why a second copy of the loop: gradient action search (:mod:`sbrl.action_search`) runs
    one small SCG per greedy action — about 40 evaluations of a 30-variable function — and
    Python's per-operation overhead in :func:`scg_batch` is some 50× that arithmetic.
    """
    x = x0.copy()
    n_vars = x.shape[0]
    f_old = f(x, args)
    g_new = g(x, args)
    if n_vars == 0 or max_iter == 0:
        return x, f_old, 0, False
    g_old = g_new.copy()
    d = -g_new
    success = True
    n_success = 0
    beta = min(max(beta, BETA_MIN), BETA_MAX)
    eps = np.finfo(np.float64).eps
    mu = kappa = theta = 0.0
    n_iter = 0
    for _ in range(max_iter):
        n_iter += 1
        if success:  # curvature along d (Møller step 2)
            mu = np.dot(d, g_new)
            if mu >= 0.0:  # lost descent: restart with steepest descent
                d = -g_new
                mu = np.dot(d, g_new)
            kappa = np.dot(d, d)
            if kappa < eps:  # search direction vanished
                return x, f_old, n_iter - 1, True
            sigma = sigma0 / np.sqrt(kappa)
            g_plus = g(x + sigma * d, args)
            theta = np.dot(d, g_plus - g_new) / sigma
        delta = theta + beta * kappa  # Møller step 3, made positive (step 4)
        if delta <= 0.0:
            delta = beta * kappa
            beta = beta - theta / kappa
        alpha = -mu / delta  # step 5
        step = alpha * d
        x_new = x + step
        f_new = f(x_new, args)
        Delta = 2.0 * (f_new - f_old) / (alpha * mu)  # step 6
        success = Delta >= 0.0 and np.isfinite(f_new)
        if success:
            n_success += 1
            f_change = f_new - f_old
            x = x_new
            f_old = f_new
            if np.max(np.abs(step)) < x_tol and abs(f_change) < f_tol:
                return x, f_old, n_iter, True
            g_old = g_new
            g_new = g(x, args)
            if np.dot(g_new, g_new) == 0.0:  # gradient vanished
                return x, f_old, n_iter, True
        if Delta < 0.25:  # steps 7-8
            beta = min(4.0 * beta, BETA_MAX)
        elif Delta > 0.75:
            beta = max(0.5 * beta, BETA_MIN)
        if n_success == n_vars:  # step 9: restart every n_vars successes, else Polak-Ribière
            d = -g_new
            n_success = 0
        elif success:
            gamma = np.dot(g_new - g_old, g_new) / (-mu)
            d = gamma * d - g_new
    return x, f_old, n_iter, False
