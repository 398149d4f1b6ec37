"""The RVM posterior in closed form and the noise-precision helpers (dissertation section 2.5).

Model: t = Φw + ε, ε ~ N(0, β⁻¹ I), w_i ~ N(0, α_i⁻¹); for the M in-model columns Φ (N × M)

    Σ = (β ΦᵀΦ + A)⁻¹,   μ = β Σ Φᵀ t,   A = diag(α)                               (eq. 2.11)
    L = log N(t | 0, C),  C = β⁻¹ I + Φ A⁻¹ Φᵀ                                      (eq. 2.12)
      = ½ [N log β − β‖t − Φμ‖² − μᵀAμ + Σ log α_i − log|Σ⁻¹| − N log 2π]         (eq. 2.13)

:func:`posterior` computes them through a Cholesky factor of Σ⁻¹ = βΦᵀΦ + A. It serves the
fixed-basis RVM (whose bases are all given) and is the independent reference the sequential
algorithm (:mod:`sbrl.fa.sequential`) is tested against.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Tuple

import numpy as np
from numba import njit
from scipy.linalg import solve_triangular
from scipy.linalg.lapack import dpotrf

LOG_2PI = float(np.log(2.0 * np.pi))

#: β is kept in [BETA_MIN_FACTOR / E[t²], BETA_MAX_FACTOR / var(t)] (the reference
#: implementation, Tipping's SparseBayes, caps β at 1e6 / var(t)).
BETA_MAX_FACTOR = 1e6
BETA_MIN_FACTOR = 1e-6


class JitterWarning(RuntimeWarning):
    """Σ⁻¹ = βΦᵀΦ + A was not numerically positive definite and a diagonal jitter was added
    to factorise it: the posterior and evidence are those of a slightly perturbed model."""


@njit(cache=True)
def _block_sum(a, lo, n):
    """numpy's sum of a block of at most 128 terms a[lo:lo + n]: below 8 one running sum;
    else eight interleaved sums joined as ((0+1)+(2+3))+((4+5)+(6+7)), then the remainder."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - n % 8:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True)
def _pairwise_sum(a, lo, n):
    """a[lo] + … + a[lo + n − 1] in numpy's order, so that compiled code gets
    ``np.add.reduce``'s bits (tests/test_rvm.py checks it): numpy's pairwise summation, blocks
    of at most 128 terms (:func:`_block_sum`), a longer range the sum of its two halves split
    at a multiple of 8. The halving is walked with an explicit stack (numba's cache cannot
    hold a recursive function called from another module)."""
    if n <= 128:
        return _block_sum(a, lo, n)
    los = np.empty(128, dtype=np.int64)
    ns = np.empty(128, dtype=np.int64)
    stage = np.empty(128, dtype=np.int64)  # 0: not split yet; 1: left half pending; 2: right half pending
    left = np.empty(128)
    top = 0
    los[0], ns[0], stage[0] = lo, n, 0
    while True:
        if ns[top] > 128 and stage[top] == 0:  # split: the left half first
            n2 = ns[top] // 2
            n2 -= n2 % 8
            stage[top] = 1
            los[top + 1], ns[top + 1], stage[top + 1] = los[top], n2, 0
            top += 1
            continue
        v = _block_sum(a, los[top], ns[top])
        top -= 1
        while top >= 0 and stage[top] == 2:  # a right half done: its range's sum is left + right
            v = left[top] + v
            top -= 1
        if top < 0:
            return v
        left[top] = v  # a left half done: now the right half
        stage[top] = 2
        n2 = ns[top] // 2
        n2 -= n2 % 8
        los[top + 1], ns[top + 1], stage[top + 1] = los[top] + n2, ns[top] - n2, 0
        top += 1


@njit(cache=True)
def _mean_square_and_var(t):
    """(mean(t²), var(t)) of a 1-D float64 array; (0, 0) if empty."""
    n = t.shape[0]
    if n == 0:
        return 0.0, 0.0
    m = _pairwise_sum(t, 0, n) / n
    sq = np.empty(n)
    dev = np.empty(n)
    for i in range(n):
        sq[i] = t[i] * t[i]
        d = t[i] - m
        dev[i] = d * d
    return _pairwise_sum(sq, 0, n) / n, _pairwise_sum(dev, 0, n) / n


@njit(cache=True)
def _target_scale(t):
    ms, var = _mean_square_and_var(t)
    var = max(var, 1e-12 * max(1.0, ms))
    return var, max(max(ms, var), 1e-12)


@njit(cache=True)
def _beta_limits(t):
    var, ms = _target_scale(t)
    return BETA_MIN_FACTOR / ms, BETA_MAX_FACTOR / var


@njit(cache=True)
def _initial_beta(t):
    ms, var = _mean_square_and_var(t)
    if var <= 1e-12 * max(1.0, ms):
        var = ms if ms > 0 else 1.0
    return 1.0 / (0.01 * var)


def _as_vector(t) -> np.ndarray:
    return np.ascontiguousarray(t, dtype=float).ravel()


def mean_square_and_var(t: np.ndarray) -> Tuple[float, float]:
    """(mean(t²), var(t)); (0, 0) for an empty t (any shape: taken flat)."""
    ms, var = _mean_square_and_var(_as_vector(t))
    return float(ms), float(var)


def target_scale(t: np.ndarray) -> Tuple[float, float]:
    """(variance used for the β cap, mean square used for the β floor). The variance is
    floored at 1e-12 · max(1, mean t²), so that a constant target gets a large but finite β
    (an honest "almost no noise") instead of a division by zero."""
    var, ms = _target_scale(_as_vector(t))
    return float(var), float(ms)


def beta_limits(t: np.ndarray) -> Tuple[float, float]:
    """The range β is kept in (see BETA_MAX_FACTOR)."""
    lo, hi = _beta_limits(_as_vector(t))
    return float(lo), float(hi)


def initial_beta(t: np.ndarray) -> float:
    """β₀ = 1 / (0.1 · std(t))², the reference implementation's start (Tipping & Faul 2003,
    section 4). For a constant or single target, whose std is 0, the root mean square takes
    the place of the std."""
    return float(_initial_beta(_as_vector(t)))


def clipped_initial_beta(beta_init, t: np.ndarray) -> float:
    """``beta_init`` (validated by the estimator) or :func:`initial_beta` within the limits."""
    if beta_init is not None:
        return float(beta_init)
    lo, hi = beta_limits(t)
    return float(np.clip(initial_beta(t), lo, hi))


def cholesky_upper(H: np.ndarray) -> np.ndarray:
    """Upper Cholesky factor U (UᵀU = H). If rounding has made H numerically indefinite, a
    diagonal jitter (relative to the mean diagonal, grown from 1e-12) is added and a
    :class:`JitterWarning` is issued."""
    U, info = dpotrf(H, lower=0, clean=1)
    if info == 0:
        return U
    scale = float(np.mean(np.abs(np.diag(H)))) or 1.0
    for jitter in 10.0 ** np.arange(-12, 1):
        U, info = dpotrf(H + jitter * scale * np.eye(len(H)), lower=0, clean=1)
        if info == 0:
            warnings.warn(
                f"beta Phi'Phi + A is not numerically positive definite; factorised with a diagonal jitter of "
                f"{jitter:.0e} x its mean diagonal", JitterWarning, stacklevel=3)
            return U
    raise np.linalg.LinAlgError("beta Phi'Phi + A is not positive definite even with jitter")


@dataclass
class Posterior:
    """μ, Σ and the evidence for fixed α, β on the in-model columns (eq. 2.11, 2.13)."""

    mu: np.ndarray
    sigma: np.ndarray
    residual_ss: float  # ‖t − Φμ‖²
    gamma: np.ndarray  # γ_i = 1 − α_i Σ_ii, how well-determined w_i is (eq. 2.14)
    log_evidence: float


def posterior(Phi: np.ndarray, t: np.ndarray, alpha: np.ndarray, beta: float) -> Posterior:
    """The closed form of eq. 2.11 and L of eq. 2.13 for the columns ``Phi`` (N, M) with
    precisions ``alpha`` (M,). M = 0 is the empty model: L = log N(t | 0, β⁻¹I)."""
    N, M = Phi.shape
    if M == 0:
        rss = float(t @ t)
        L = 0.5 * (N * np.log(beta) - beta * rss - N * LOG_2PI)
        return Posterior(np.zeros(0), np.zeros((0, 0)), rss, np.zeros(0), float(L))
    H = beta * (Phi.T @ Phi)
    H[np.diag_indices(M)] += alpha
    U = cholesky_upper(H)
    U_inv = solve_triangular(U, np.eye(M), lower=False)
    sigma = U_inv @ U_inv.T
    mu = beta * (sigma @ (Phi.T @ t))
    e = t - Phi @ mu
    rss = float(e @ e)
    log_det_H = 2.0 * float(np.sum(np.log(np.diag(U))))
    gamma = 1.0 - alpha * np.einsum("ij,ij->i", U_inv, U_inv)
    L = 0.5 * (N * np.log(beta) - beta * rss - float(alpha @ (mu * mu)) + float(np.sum(np.log(alpha)))
               - log_det_H - N * LOG_2PI)
    return Posterior(mu, sigma, rss, gamma, float(L))


def log_evidence_direct(Phi: np.ndarray, t: np.ndarray, alpha: np.ndarray, beta: float) -> float:
    """L of eq. 2.13 from a QR factorisation of the stacked design B = [√β Φ; √A] — the
    independent check, sharing nothing with :func:`posterior` or the sequential algorithm.

    BᵀB = βΦᵀΦ + A = Σ⁻¹, so log|Σ⁻¹| = 2 Σ log|R_ii| for B = QR, and
    β‖t − Φμ‖² + μᵀAμ = min_w ‖[√β t; 0] − B w‖² is a least-squares residual; neither forms
    ΦᵀΦ, whose condition number is that of Φ squared (the N × N form of eq. 2.12 loses
    whole nats at β ~ 1e6 with near-collinear bases; this one agrees with 40-digit
    arithmetic there to ~1e-9 relative)."""
    N, M = Phi.shape
    L0 = 0.5 * (N * np.log(beta) - N * LOG_2PI)
    if M == 0:
        return float(L0 - 0.5 * beta * (t @ t))
    B = np.vstack([np.sqrt(beta) * Phi, np.diag(np.sqrt(alpha))])
    rhs = np.concatenate([np.sqrt(beta) * t, np.zeros(M)])
    Qm, Rm = np.linalg.qr(B)
    r = rhs - Qm @ (Qm.T @ rhs)
    fit = float(r @ r)
    return float(L0 + 0.5 * (np.sum(np.log(alpha)) - 2.0 * np.sum(np.log(np.abs(np.diag(Rm)))) - fit))
