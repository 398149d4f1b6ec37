"""Relevance vector machine regression by fast marginal-likelihood maximisation.

This is the sequential algorithm of Tipping & Faul (2003), "Fast marginal likelihood
maximisation for sparse Bayesian models", the RVM the dissertation uses throughout
(section 2.5, "we implement this version of RVM"), written from the equations:

Model (section 2.5)
    t = Φw + ε,  ε ~ N(0, β⁻¹ I),  w_i ~ N(0, α_i⁻¹).
    Only bases with finite α_i are in the model. For the M in-model columns Φ (N × M):
        Σ = (β ΦᵀΦ + A)⁻¹,   μ = β Σ Φᵀ t,   A = diag(α)                       (eq. 2.11)
        L = ½ [N log β − β‖t − Φμ‖² − μᵀAμ + Σ log α_i − log|Σ⁻¹| − N log 2π]  (eq. 2.13)

Sparsity and quality factors (section 3.1), for every candidate basis φ_m:
        S_m = β φ_mᵀφ_m − β² φ_mᵀ Φ Σ Φᵀ φ_m,      Q_m = β φ_mᵀ t − β² φ_mᵀ Φ Σ Φᵀ t
    out of the model s_m = S_m, q_m = Q_m; in the model s_m = α_m S_m / (α_m − S_m),
    q_m = α_m Q_m / (α_m − S_m). The evidence as a function of α_m alone is
        l(α_m) = ½ [log α_m − log(α_m + s_m) + q_m² / (α_m + s_m)]
    with a single maximum at α_m = s_m² / (q_m² − s_m) if θ_m = q_m² − s_m > 0, else at ∞.

One iteration = one action on one basis, the one that raises L most:
    add (out, θ > 0):          ΔL = ½ [(Q² − S)/S + log(S/Q²)]
    re-estimate (in, θ > 0):   ΔL = l(α_new) − l(α_old)
    delete (in, θ ≤ 0):        ΔL = −l(α_old)
As in the reference implementation (Tipping's SparseBayes), a deletion is taken whenever one
is available, and a candidate almost collinear with an in-model basis (normalised inner
product > 1 − 1e-3) is never added. The fit starts from the empty model, so the first
iteration adds the candidate with the largest normalised |φᵀt| at its optimal α — exactly
the paper's initialisation; unlike the reference, the last basis may be deleted too (an
empty model is the honest answer for, e.g., a zero target).

The noise precision is re-estimated, β = (N − Σγ_i) / ‖t − Φμ‖² with γ_i = 1 − α_i Σ_ii
(eq. 2.14), at every iteration early on, every few later and whenever no α action is left;
the update is kept only if L does not fall (else the EM step, which cannot decrease L), so
the evidence never decreases from one iteration to the next.

What makes it fast: the candidates' inner products with the in-model columns, Φ_candᵀ Φ, are
cached (adding a basis adds one column, an O(N·M_cand) product; nothing recomputes the full
Φ_candᵀΦ_cand), and Σ, μ, S, Q are changed by the rank-one formulas of the paper's appendix,
so an iteration costs O(M_cand · M). After every β change the statistics are recomputed in
full from a Cholesky factor of Σ⁻¹ (O(M_cand · M²)), which also removes the drift of the
rank-one updates. In-model s_m, q_m are always taken from the exact identities
s_j = 1/Σ_jj − α_j and q_j = μ_j / Σ_jj, which avoid the cancellation in S_m at large β.

The online RVM solves many tiny problems (a few dozen candidates, one per sample); for those
:func:`fit_single` runs the same algorithm compiled with numba (see "Compiled single-state
loop" below). The batch estimators use the numpy version.
"""

from __future__ import annotations

from contextlib import nullcontext
from dataclasses import dataclass
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np
from scipy.linalg import LinAlgError, solve_triangular
from scipy.linalg.lapack import dpotrf, dtrtri

from ._base import BaseRVM, kernel_features, resolve_kernel, single_threaded_blas
from ._validation import check_hyper, check_X, check_y

__all__ = ["RVM", "FixedBasisRVM"]

LOG_2PI = float(np.log(2.0 * np.pi))

#: Candidates whose normalised inner product with an in-model basis exceeds this are not
#: added (the reference implementation's collinearity guard).
COLLINEAR = 1.0 - 1e-3
#: α of an initial basis whose single-basis optimum is at infinity (normalised units).
INIT_ALPHA_MAX = 1e3
#: An out-of-model candidate with S_m ≤ this · β lies (numerically) in the span of the model.
S_REL_MIN = 1e-10
#: β is kept in [BETA_MIN_FACTOR / E[t²], BETA_MAX_FACTOR / var(t)] (reference: 1e6 / var(t)).
BETA_MAX_FACTOR = 1e6
BETA_MIN_FACTOR = 1e-6
#: β is re-estimated at each of the first BETA_EVERY_UNTIL iterations, then every
#: BETA_EVERY-th one, and whenever no α action is worth taking.
BETA_EVERY_UNTIL = 10
BETA_EVERY = 5
#: FixedBasisRVM: a basis whose α exceeds this (normalised units) is switched off.
ALPHA_CAP = 1e12


# ======================================================================================
# Numerical core
# ======================================================================================
_add = np.add.reduce


def _mean_square_and_var(t: np.ndarray) -> Tuple[float, float]:
    """(np.mean(t * t), np.var(t)), 0.0 for an empty t. For a 1-D array they are computed as
    numpy computes them (sum, then divide: the same bits) without the per-call overhead of
    np.mean / np.var, which dominates on the online RVM's few stored targets."""
    n = t.size
    if not n:
        return 0.0, 0.0
    if t.ndim != 1:
        return float(np.mean(t * t)), float(np.var(t))
    d = t - _add(t) / n
    return float(_add(t * t) / n), float(_add(d * d) / n)


def target_scale(t: np.ndarray) -> Tuple[float, float]:
    """(variance used for the β cap and initial β, mean square used for the β floor).

    The variance is floored at (1e-6)² · max(1, mean t²) so that a constant target gives a
    large but finite β (an honest "almost no noise") instead of a division by zero.
    """
    t = np.asarray(t, dtype=float)
    ms, var = _mean_square_and_var(t)
    var = max(var, 1e-12 * max(1.0, ms))
    return var, max(ms, var, 1e-12)


def beta_limits(t: np.ndarray) -> Tuple[float, float]:
    var, ms = target_scale(t)
    return BETA_MIN_FACTOR / ms, BETA_MAX_FACTOR / var


def initial_beta(t: np.ndarray) -> float:
    """β₀ = 1 / (0.1 · std(t))², the reference implementation's start. For a constant (or a
    single) target, whose std is 0, the root mean square takes the place of the std."""
    t = np.asarray(t, dtype=float)
    ms, var = _mean_square_and_var(t)
    if var <= 1e-12 * max(1.0, ms):
        var = ms if ms > 0 else 1.0
    return 1.0 / (0.01 * var)


def _cholesky_upper(H: np.ndarray) -> np.ndarray:
    """Upper Cholesky factor U (UᵀU = H) of a symmetric positive-definite H. If rounding has
    made H numerically indefinite, a tiny diagonal jitter (relative to its mean diagonal)
    is added and grown until the factorisation succeeds.

    LAPACK's dpotrf is called directly: the matrices are small (M × M, M ≈ 10) and called
    for thousands of times in online use, where scipy.linalg.cholesky's checks dominate."""
    U, info = dpotrf(H, lower=0, clean=1)
    if info == 0:
        return U
    scale = float(np.mean(np.abs(np.diag(H)))) or 1.0
    for jitter in 10.0 ** np.arange(-12, 1):
        U, info = dpotrf(H + jitter * scale * np.eye(len(H)), lower=0, clean=1)
        if info == 0:
            return U
    raise LinAlgError("Σ⁻¹ is not positive definite even with jitter")  # pragma: no cover


def _triangular_inverse(U: np.ndarray) -> np.ndarray:
    """U⁻¹ of an upper-triangular U (LAPACK dtrtri), so that Σ = U⁻¹U⁻ᵀ."""
    U_inv, info = dtrtri(U, lower=0)
    if info != 0:  # pragma: no cover - U from a successful Cholesky has a positive diagonal
        return solve_triangular(U, np.eye(len(U)), lower=False)
    return U_inv


@dataclass
class Posterior:
    """μ, Σ and the evidence for fixed α, β on the in-model columns (eq. 2.11, 2.13)."""

    mu: np.ndarray
    sigma: np.ndarray
    U_inv: np.ndarray  # Σ = U⁻¹ U⁻ᵀ
    log_det_H: float  # log |Σ⁻¹|
    residual_ss: float  # ‖t − Φμ‖²
    gamma_sum: float  # Σ_i γ_i, γ_i = 1 − α_i Σ_ii
    log_evidence: float


def posterior(
    Phi: np.ndarray, t: np.ndarray, alpha: np.ndarray, beta: float, PhiTPhi=None, PhiTt=None
) -> Posterior:
    """The closed form of eq. 2.11 via a Cholesky factor of Σ⁻¹ = βΦᵀΦ + A, and L (eq. 2.13).

    ``Phi`` is (N, M) (the in-model columns), ``alpha`` (M,). ``PhiTPhi``/``PhiTt`` may be
    passed when cached. Works for M = 0 (the empty model: L = log N(t | 0, β⁻¹I)).
    """
    N, M = Phi.shape
    if M == 0:
        rss = float(t @ t)
        L = 0.5 * (N * np.log(beta) - beta * rss - N * LOG_2PI)
        z = np.zeros(0)
        return Posterior(z, np.zeros((0, 0)), np.zeros((0, 0)), 0.0, rss, 0.0, float(L))
    if PhiTPhi is None:
        PhiTPhi = Phi.T @ Phi
    if PhiTt is None:
        PhiTt = Phi.T @ t
    H = beta * PhiTPhi
    H[np.diag_indices(M)] += alpha
    U = _cholesky_upper(H)
    U_inv = _triangular_inverse(U)
    sigma = U_inv @ U_inv.T
    mu = beta * (sigma @ PhiTt)
    e = t - Phi @ mu
    rss = float(e @ e)
    log_det_H = 2.0 * float(np.sum(np.log(np.diag(U))))
    gamma_sum = float(np.sum(1.0 - alpha * np.einsum("ij,ij->i", U_inv, U_inv)))
    L = 0.5 * (
        N * np.log(beta) - beta * rss - float(alpha @ (mu * mu)) + float(np.sum(np.log(alpha))) - log_det_H - N * LOG_2PI
    )
    return Posterior(mu, sigma, U_inv, log_det_H, rss, gamma_sum, float(L))


def _l(alpha: np.ndarray, s: np.ndarray, q: np.ndarray) -> np.ndarray:
    """l(α) = ½ [log α − log(α + s) + q²/(α + s)]: basis m's share of L (section 3.1)."""
    return 0.5 * (np.log(alpha) - np.log(alpha + s) + q * q / (alpha + s))


@dataclass
class Action:
    kind: str  # "add" | "reestimate" | "delete"
    index: int  # candidate column
    gain: float  # ΔL
    alpha: float  # new α (normalised units; inf for delete)


def normalise_columns(Phi: np.ndarray, copy: bool = True):
    """Scale every candidate column to unit norm (notes: "what makes it fast and stable").
    Returns (Φ / scale, scale, usable). A column of (numerically) zero norm — a basis far
    from every input under a narrow kernel — can explain nothing and is marked unusable."""
    Phi = np.array(Phi, dtype=float, copy=copy)
    norms = np.sqrt(np.einsum("ij,ij->j", Phi, Phi))
    usable = norms > 1e-12 * max(1.0, float(norms.max(initial=0.0)))
    scale = np.where(usable, norms, 1.0)
    Phi /= scale
    return Phi, scale, usable


class SequentialSparseBayes:
    """State of the fast marginal-likelihood maximisation for one target vector.

    Candidates are the columns of ``Phi`` (N × M_cand, raw units). They are scaled to unit
    norm internally (which leaves L unchanged and only rescales α and w); all α, μ, Σ inside
    are in the normalised units; a warm-start ``alpha`` is given in raw units and
    :meth:`result` converts back. ``active`` lists the candidates that start in the model.
    """

    def __init__(
        self,
        Phi: np.ndarray,
        t: np.ndarray,
        beta: float,
        active: Sequence[int] = (),
        alpha: Optional[Sequence[float]] = None,
        beta_limits: Optional[Tuple[float, float]] = None,
        allow_empty: bool = True,
        copy: bool = True,
        normalised: Optional[Tuple[np.ndarray, np.ndarray]] = None,
    ):
        if normalised is None:
            Phi, self.scale, self.usable = normalise_columns(Phi, copy=copy)
        else:  # (scale, usable) of a Phi that is already normalised (shared between outputs)
            self.scale, self.usable = normalised
        self.Phi = Phi
        self.N, self.n_cand = Phi.shape
        self.t = np.asarray(t, dtype=float)
        self.PhiTt = self.Phi.T @ self.t
        self.beta = float(beta)
        self.beta_limits = beta_limits if beta_limits is not None else (0.0, np.inf)
        self.allow_empty = allow_empty
        # Samples no longer stored (forgotten by the online RVM) still inform the noise: their
        # count and residual sum of squares enter the β update and L as a fixed likelihood term
        # ½ [n_f log β − β RSS_f − n_f log 2π]. Zero for the batch RVM.
        self.extra_n = 0.0
        self.extra_rss = 0.0
        self.in_model = np.zeros(self.n_cand, dtype=bool)
        self.max_cos = np.zeros(self.n_cand)  # max_j |φ_mᵀφ_j| over in-model j (unit columns)
        # cache Φ_candᵀ Φ_in (M_cand × M): each add appends one column, a delete drops one
        self.active: List[int] = [int(j) for j in active]
        self.B = self.Phi.T @ self.Phi[:, self.active]
        if self.active:
            self.in_model[self.active] = True
            self.max_cos = np.max(np.abs(self.B), axis=1)
        if alpha is None:
            self.alpha = self.initial_alpha(self.active)
        else:  # given in raw units (a warm start): α_normalised = α_raw / ‖φ‖²
            alpha = np.asarray(alpha, dtype=float)
            if alpha.shape != (len(self.active),):
                raise ValueError("one α per initial basis is needed")
            self.alpha = alpha / self.scale[self.active] ** 2 if self.active else np.zeros(0)
        self.refresh()

    # -- helpers ---------------------------------------------------------------------
    def initial_alpha(self, idx: Sequence[int]) -> np.ndarray:
        """Single-basis optimum α = ‖φ‖² / ((φᵀt)²/‖φ‖² − 1/β) for unit-norm φ, i.e.
        1 / ((φᵀt)² − 1/β); INIT_ALPHA_MAX where that is negative (Tipping & Faul, sec. 4)."""
        idx = np.asarray(idx, dtype=int)
        denom = self.PhiTt[idx] ** 2 - 1.0 / self.beta
        return np.where(denom > 0, 1.0 / np.where(denom > 0, denom, 1.0), INIT_ALPHA_MAX)

    def _append_cache(self, j: int) -> None:
        # The one O(N · M_cand) product of an add: the new column of Φ_candᵀ Φ_in.
        col = self.Phi.T @ self.Phi[:, j]
        self.B = np.column_stack([self.B, col])
        self.active.append(j)
        self.in_model[j] = True
        np.maximum(self.max_cos, np.abs(col), out=self.max_cos)

    def posterior(self, beta: Optional[float] = None) -> Posterior:
        """Exact μ, Σ, L for the current α at ``beta`` (default: the current β)."""
        act = self.active
        return posterior(
            self.Phi[:, act],
            self.t,
            self.alpha,
            self.beta if beta is None else beta,
            PhiTPhi=self.B[act, :],
            PhiTt=self.PhiTt[act],
        )

    def refresh(self, post: Optional[Posterior] = None) -> Posterior:
        """Recompute Σ, μ, S, Q in full from a Cholesky factor (after β changes); this also
        resets the tracked evidence ``self.L`` to its exact value."""
        if post is None:
            post = self.posterior()
        self.sigma, self.mu = post.sigma, post.mu
        beta = self.beta
        if self.active:
            W = self.B @ post.U_inv  # row m: (Φᵀφ_m)ᵀ U⁻¹, so ‖W_m‖² = φ_mᵀΦ Σ Φᵀφ_m
            self.S = beta - beta * beta * np.einsum("ij,ij->i", W, W)
            self.Q = beta * (self.PhiTt - self.B @ self.mu)
        else:
            self.S = np.full(self.n_cand, beta)
            self.Q = beta * self.PhiTt
        self.last_posterior = post
        self.L = post.log_evidence
        self.fresh = True
        return post

    # -- one iteration ---------------------------------------------------------------
    def factors(self) -> Tuple[np.ndarray, np.ndarray]:
        """s_m, q_m for every candidate (out: S, Q; in: from Σ and μ, see module doc)."""
        s, q = self.S.copy(), self.Q.copy()
        if self.active:
            d = np.diagonal(self.sigma)
            # s_j = 1/Σ_jj − α_j = γ_j/Σ_jj. γ_j = 1 − α_jΣ_jj lies in (0, 1] in exact
            # arithmetic; γ_j ≤ 1e-8 is rounding noise (or drift of the rank-one updates),
            # for which s_j, q_j and hence ΔL mean nothing: such bases are flagged.
            raw = 1.0 / d - self.alpha
            self.unreliable = raw <= 1e-8 / d
            s[self.active] = np.where(self.unreliable, 1e-8 / d, raw)
            q[self.active] = self.mu / d
        else:
            self.unreliable = np.zeros(0, dtype=bool)
        return s, q

    def best_action(self, tol: float = 0.0) -> Optional[Action]:
        """The action with the largest ΔL; a deletion worth more than ``tol`` is preferred
        whenever one is available (the reference implementation's rule). None if nothing
        raises L."""
        s, q = self.factors()
        if self.unreliable.any() and not self.fresh:
            self.refresh()  # remove the drift of the rank-one updates, then look again
            s, q = self.factors()
        theta = q * q - s
        if self.active:
            act = self.active
            s_in, q_in, th_in = s[act], q[act], theta[act]
            l_old = _l(self.alpha, s_in, q_in)
            # -- delete: in the model with θ ≤ 0, whose optimum is α = ∞: ΔL = −l(α_old).
            #    Bases flagged unreliable (numerically undetermined, see factors) take no
            #    action: their ΔL would be rounding noise.
            dele = (th_in <= 0) & ~self.unreliable
            best_delete = None
            if dele.any() and (self.allow_empty or len(act) > 1):
                gains = np.where(dele, -l_old, -np.inf)
                p = int(np.argmax(gains))
                if gains[p] > tol:
                    return Action("delete", act[p], float(gains[p]), np.inf)
                best_delete = Action("delete", act[p], float(gains[p]), np.inf)
            # -- re-estimate: in the model with θ > 0, α_new = s²/θ: ΔL = l(α_new) − l(α_old)
            with np.errstate(under="ignore"):
                a_new = s_in * s_in / np.where(th_in > 0, th_in, 1.0)
            ok = (th_in > 0) & ~self.unreliable & (a_new > 0) & np.isfinite(a_new)
            if ok.any():
                a_new = np.where(ok, a_new, 1.0)
                gains = np.where(ok, _l(a_new, s_in, q_in) - l_old, -np.inf)
                p = int(np.argmax(gains))
                best = Action("reestimate", act[p], float(gains[p]), float(a_new[p]))
            else:
                best = None
            if best_delete is not None and (best is None or best_delete.gain > best.gain):
                best = best_delete
        else:
            best = None
        # -- add: out of the model, θ > 0, not (numerically) in the span of the model and
        #    not collinear with an in-model basis: ΔL = ½[(Q²−S)/S + log(S/Q²)] = ½(r−1−log r)
        addable = (theta > 0) & self.usable & ~self.in_model & (self.S > S_REL_MIN * self.beta) & (self.max_cos < COLLINEAR)
        if addable.any():
            cand = np.flatnonzero(addable)
            r = q[cand] ** 2 / s[cand]
            gains = 0.5 * (r - 1.0 - np.log(r))
            k = int(np.argmax(gains))
            if best is None or gains[k] > best.gain:
                m = int(cand[k])
                best = Action("add", m, float(gains[k]), float(s[m] ** 2 / theta[m]))
        if best is None or not best.gain > 0:
            return None
        return best

    def apply(self, act: Action) -> None:
        """Rank-one updates of Σ, μ, S, Q (Tipping & Faul 2003, appendix); L += ΔL."""
        beta = self.beta
        if act.kind == "add":
            i = act.index
            a_i = act.alpha
            Sii = 1.0 / (a_i + self.S[i])  # new diagonal element Σ_ii
            mu_i = Sii * self.Q[i]
            n_old = len(self.active)
            self._append_cache(i)  # B gains the column Φ_candᵀ φ_i
            b_new = self.B[:, -1]
            if n_old:
                Sc = beta * (self.sigma @ b_new[self.active[:-1]])  # β Σ Φᵀ φ_i
                e_m = beta * (b_new - self.B[:, :-1] @ Sc)  # β φ_mᵀ (φ_i − β ΦΣΦᵀ φ_i)
                sigma = np.empty((n_old + 1, n_old + 1))
                sigma[:n_old, :n_old] = self.sigma + Sii * np.outer(Sc, Sc)
                sigma[:n_old, n_old] = sigma[n_old, :n_old] = -Sii * Sc
                sigma[n_old, n_old] = Sii
                self.sigma = sigma
                self.mu = np.append(self.mu - mu_i * Sc, mu_i)
            else:
                e_m = beta * b_new
                self.sigma = np.array([[Sii]])
                self.mu = np.array([mu_i])
            self.S -= Sii * e_m * e_m
            self.Q -= mu_i * e_m
            self.alpha = np.append(self.alpha, a_i)
        elif act.kind == "reestimate":
            p = self.active.index(act.index)
            d_alpha = act.alpha - self.alpha[p]
            if d_alpha != 0:
                Sj = self.sigma[:, p].copy()
                kappa = 1.0 / (Sj[p] + 1.0 / d_alpha)
                mu_j = self.mu[p]
                v = beta * (self.B @ Sj)  # β Φ_candᵀ Φ Σ_j
                self.sigma -= kappa * np.outer(Sj, Sj)
                self.mu -= (kappa * mu_j) * Sj
                self.S += kappa * v * v
                self.Q += (kappa * mu_j) * v
                self.alpha[p] = act.alpha
        elif act.kind == "delete":
            j = act.index
            p = self.active.index(j)
            d = self.sigma[p, p]
            s_j, q_j = 1.0 / d - self.alpha[p], self.mu[p] / d  # after deletion S_j, Q_j exactly
            Sj = self.sigma[:, p].copy()
            mu_j = self.mu[p]
            v = beta * (self.B @ Sj)
            sigma = self.sigma - np.outer(Sj, Sj) / d
            mu = self.mu - (mu_j / d) * Sj
            self.S += v * v / d
            self.Q += (mu_j / d) * v
            keep = np.arange(len(self.active)) != p
            self.sigma = sigma[np.ix_(keep, keep)]
            self.mu = mu[keep]
            self.alpha = self.alpha[keep]
            self.B = self.B[:, keep]
            del self.active[p]
            self.in_model[j] = False
            self.max_cos = np.max(np.abs(self.B), axis=1) if self.active else np.zeros(self.n_cand)
            self.S[j], self.Q[j] = max(s_j, 0.0), q_j
        else:  # pragma: no cover
            raise ValueError(act.kind)
        self.L += act.gain
        self.fresh = False

    # -- β ---------------------------------------------------------------------------
    def noise_statistics(self) -> Tuple[float, float, float]:
        """(N, Σγ_i, ‖t − Φμ‖²) from the current (rank-one updated) μ, Σ, including the
        forgotten samples of the online RVM."""
        if self.active:
            e = self.t - self.Phi[:, self.active] @ self.mu
            g = float(np.sum(1.0 - self.alpha * np.diagonal(self.sigma)))
        else:
            e, g = self.t, 0.0
        return self.N + self.extra_n, g, float(e @ e) + self.extra_rss

    def residuals(self) -> np.ndarray:
        """t − Φμ for every sample (current μ)."""
        return self.t - self.Phi[:, self.active] @ self.mu if self.active else self.t.copy()

    def result(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Posterior]:
        """(active candidate indices sorted, α, μ, Σ) in raw units, and the final posterior
        (recomputed exactly unless nothing changed since the last full recomputation)."""
        post = self.last_posterior if self.fresh else self.refresh()
        order = np.argsort(self.active, kind="stable")
        act = np.asarray(self.active, dtype=int)[order]
        sc = self.scale[act]
        alpha = self.alpha[order] * sc**2
        mu = post.mu[order] / sc
        sigma = post.sigma[np.ix_(order, order)] / np.outer(sc, sc)
        return act, alpha, mu, sigma, post


def _extra_term(st: SequentialSparseBayes, beta: float) -> float:
    if not st.extra_n:
        return 0.0
    return 0.5 * (st.extra_n * np.log(beta) - beta * st.extra_rss - st.extra_n * LOG_2PI)


def total_evidence(states: Sequence[SequentialSparseBayes], exact: bool = True) -> float:
    """Σ_k L_k (eq. 2.13) over states sharing β, plus the forgotten-samples term (online).
    ``exact=False`` uses the tracked value (last exact L plus the ΔL of each action since)."""
    if exact:
        L = sum(st.posterior().log_evidence for st in states)
    else:
        L = sum(st.L for st in states)
    return float(L + sum(_extra_term(st, st.beta) for st in states))


def pooled_beta_update(states: Sequence[SequentialSparseBayes], limits: Tuple[float, float]) -> float:
    """Re-estimate one β shared by all ``states`` (one state: the usual RVM).

    MacKay's update β = (Σ_k N_k − Σ_k Σ_i γ_ik) / Σ_k ‖t_k − Φμ_k‖² (eq. 2.14; for K outputs
    the moRVM β_shared of section 3.1.2). It is a fixed-point step and can overshoot, so it is
    accepted only if the (pooled) evidence does not fall; otherwise the EM step
    1/β = (Σ‖e‖² + Σγ/β) / ΣN, which never decreases L, is tried, and failing that β stays.
    Returns the evidence gain.
    """
    beta = states[0].beta
    L_old = total_evidence(states, exact=False)
    n = g = rss = 0.0
    for st in states:
        n_k, g_k, rss_k = st.noise_statistics()
        n, g, rss = n + n_k, g + g_k, rss + rss_k
    lo, hi = limits
    mackay = hi if rss <= 0 else max(n - g, 1e-12) / rss
    em_denominator = rss + g / beta
    em = hi if em_denominator <= 0 else n / em_denominator
    for b_new in (mackay, em):
        b_new = float(np.clip(b_new, lo, hi))
        if b_new == beta:
            return 0.0
        posts = [st.posterior(b_new) for st in states]
        L_new = sum(p.log_evidence for p in posts) + sum(_extra_term(st, b_new) for st in states)
        if L_new >= L_old:
            for st, post in zip(states, posts):
                st.beta = b_new
                st.refresh(post)
            return L_new - L_old
    return 0.0


def maximise_evidence(
    states: Sequence[SequentialSparseBayes],
    max_iter: int,
    tol: float,
    fit_beta: bool = True,
    beta_limits: Optional[Tuple[float, float]] = None,
    record: bool = True,
    beta_schedule: bool = True,
) -> Tuple[int, List[float], bool]:
    """Run the sequential algorithm on ``states`` (which share β when there are several).

    Each iteration every state takes its best action if it raises its evidence by more than
    ``tol``. β is re-estimated whenever no α action is worth taking and, with
    ``beta_schedule`` (a fit from scratch), also on the reference implementation's schedule:
    every iteration for the first BETA_EVERY_UNTIL, then every BETA_EVERY-th. The loop stops
    when neither an α action nor the β update raises L by more than ``tol``, or after
    ``max_iter`` iterations. ``record`` keeps the exact L after every iteration.
    Returns (n_iter, evidence path, converged).
    """
    if beta_limits is None:
        beta_limits = states[0].beta_limits
    path = [total_evidence(states, exact=False)] if record else []
    n_iter, converged = 0, False
    for it in range(1, max_iter + 1):
        n_iter = it
        acted = False
        for st in states:
            act = st.best_action(tol)
            if act is not None and act.gain > tol:
                st.apply(act)
                acted = True
        beta_gain = 0.0
        if fit_beta and (not acted or (beta_schedule and (it <= BETA_EVERY_UNTIL or it % BETA_EVERY == 0))):
            beta_gain = pooled_beta_update(states, beta_limits)
        if record:
            path.append(total_evidence(states, exact=True))
        if not acted and beta_gain <= tol:
            converged = True
            break
    return n_iter, path, converged


# ======================================================================================
# Compiled single-state loop (online RVM)
# ======================================================================================
# The online RVM runs the algorithm above once per sample on a few dozen stored samples,
# where the numpy version spends almost all its time in the Python overhead of hundreds of
# tiny array operations per iteration (≈ 100 µs per iteration). ``fit_single`` runs the same
# algorithm — the same actions and tie-breaking (np.argmax's first maximum), rank-one
# updates, unreliable-basis refresh, β rule (MacKay, then EM, kept only if L does not fall)
# and stopping rule as SequentialSparseBayes + maximise_evidence on one state — as one
# numba-compiled function with explicit loops (≈ 1 µs per iteration; no BLAS: the matrices
# are tiny), compiled with FMA contraction like the BLAS kernels numpy calls. (Accuracy
# matters in the ill-conditioned regime below: on boRVM streams with refresh_targets, plain
# loops, or loops with reassociated (vectorised) sums, blew up more often than numpy; with
# FMA contraction only, the compiled and numpy streams' errors have the same distribution.)
#
# Only the floating-point summation order differs from the numpy/LAPACK version, so the two
# agree to rounding, not bit for bit: on well-conditioned problems they take the same actions
# and give the same fit to ~1e-12 (quantities that are themselves ill-determined, such as a
# huge α or the β of an interpolating fit, to ~1e-8). Where the problem is ill-conditioned —
# typically ``refresh_targets=True`` with a large buffer, when the stored targets are the
# model's own predictions and cond(Σ⁻¹) reaches 1e15 — rounding decides between near-equal
# actions and the two versions' streams part ways after a few dozen samples, as the numpy
# version's would on another BLAS; their results are statistically the same (tests, and
# the report of the change). Without numba the numpy version is used.
try:  # pragma: no cover - numba is a dependency; the fallback keeps the numpy path usable
    from numba import njit as _njit
except ImportError:  # pragma: no cover
    _njit = None

#: ``fit_single`` is used when numba is importable (tests switch it off to compare).
USE_COMPILED = _njit is not None


def fit_context():
    """The context for a run of :func:`fit_single`: nothing for the compiled loop (it calls
    no BLAS), one BLAS thread for the numpy version."""
    return nullcontext() if USE_COMPILED else single_threaded_blas()


@dataclass
class SingleFit:
    """What a single-state fit leaves: the sorted in-model candidates with their α, μ, Σ in
    raw units (as :meth:`SequentialSparseBayes.result`), β, the exact final evidence, the
    residuals t − Φμ of every sample, and the number of iterations."""

    act: np.ndarray
    alpha: np.ndarray
    mu: np.ndarray
    sigma: np.ndarray
    beta: float
    log_evidence: float
    residuals: np.ndarray
    n_iter: int


def _fit_single_numpy(Phi, t, beta, active, alpha, limits, extra_n, extra_rss, max_iter, tol, fit_beta, beta_schedule):
    st = SequentialSparseBayes(Phi, t, beta, active=active, alpha=alpha, beta_limits=limits)
    st.extra_n, st.extra_rss = float(extra_n), float(extra_rss)
    n_iter, _, _ = maximise_evidence([st], max_iter, tol, fit_beta=fit_beta, record=False, beta_schedule=beta_schedule)
    act, alpha_r, mu, sigma, post = st.result()
    return SingleFit(act, alpha_r, mu, sigma, st.beta, post.log_evidence, st.residuals(), n_iter)


def fit_single(
    Phi: np.ndarray,
    t: np.ndarray,
    beta: float,
    active: Sequence[int],
    alpha: Sequence[float],
    limits: Tuple[float, float],
    extra_n: float = 0.0,
    extra_rss: float = 0.0,
    max_iter: int = 100,
    tol: float = 1e-5,
    fit_beta: bool = True,
    beta_schedule: bool = False,
) -> SingleFit:
    """``maximise_evidence([SequentialSparseBayes(Phi, t, beta, active, alpha, limits)], ...)``
    followed by ``result()`` and ``residuals()``, compiled (see the section comment). ``alpha``
    is the warm start in raw units, one per ``active`` candidate."""
    if not USE_COMPILED:
        return _fit_single_numpy(
            Phi, t, beta, active, alpha, limits, extra_n, extra_rss, max_iter, tol, fit_beta, beta_schedule
        )
    act = np.asarray(active, dtype=np.int64)
    alpha = np.asarray(alpha, dtype=float)
    if alpha.shape != act.shape:
        raise ValueError("one α per initial basis is needed")
    out = _nb_fit(
        np.ascontiguousarray(Phi, dtype=float), np.ascontiguousarray(t, dtype=float), act, alpha, float(beta),
        float(limits[0]), float(limits[1]), float(extra_n), float(extra_rss), int(max_iter), float(tol), bool(fit_beta),
        bool(beta_schedule),
    )
    status, act, alpha_r, mu, sigma, beta, L, res, n_iter = out
    if status != 0:  # pragma: no cover - see _cholesky_upper
        raise LinAlgError("Σ⁻¹ is not positive definite even with jitter")
    return SingleFit(act, alpha_r, mu, sigma, beta, L, res, int(n_iter))


if _njit is not None:
    _jit = _njit(cache=True, nogil=True, fastmath={"contract"})

    @_jit
    def _nb_cholesky(H, M, U):
        """U upper with UᵀU = H[:M, :M] (the upper triangle of H is read); False if a pivot
        is not positive (LAPACK dpotf2's test)."""
        for j in range(M):
            s = H[j, j]
            for k in range(j):
                s -= U[k, j] * U[k, j]
            if not s > 0.0:
                return False
            d = np.sqrt(s)
            U[j, j] = d
            for i in range(j + 1, M):
                s = H[j, i]
                for k in range(j):
                    s -= U[k, j] * U[k, i]
                U[j, i] = s / d
            for i in range(j):
                U[j, i] = 0.0
        return True

    @_jit
    def _nb_posterior(PhiT, t, B, PhiTt, act, alpha, M, beta, H, U, Uinv, sigma, mu):
        """posterior() into U, Uinv, sigma, mu; returns (L, ok)."""
        N = t.shape[0]
        if M == 0:
            rss = 0.0
            for n in range(N):
                rss += t[n] * t[n]
            return 0.5 * (N * np.log(beta) - beta * rss - N * LOG_2PI), True
        for i in range(M):
            bi = act[i]
            for j in range(M):
                H[i, j] = beta * B[bi, j]
            H[i, i] += alpha[i]
        if not _nb_cholesky(H, M, U):
            scale = 0.0
            for i in range(M):
                scale += abs(H[i, i])
            scale /= M
            if scale == 0.0:
                scale = 1.0
            ok = False
            diag = np.empty(M)
            for i in range(M):
                diag[i] = H[i, i]
            for ex in range(-12, 1):  # H + jitter · scale · I, as _cholesky_upper
                jitter = (10.0**ex) * scale
                for i in range(M):
                    H[i, i] = diag[i] + jitter
                ok = _nb_cholesky(H, M, U)
                if ok:
                    break
            if not ok:
                return 0.0, False
        # U⁻¹ (upper), Σ = U⁻¹U⁻ᵀ
        for j in range(M):
            Uinv[j, j] = 1.0 / U[j, j]
            for i in range(j - 1, -1, -1):
                s = 0.0
                for k in range(i + 1, j + 1):
                    s += U[i, k] * Uinv[k, j]
                Uinv[i, j] = -s / U[i, i]
            for i in range(j + 1, M):
                Uinv[i, j] = 0.0
        log_det = 0.0
        for i in range(M):
            log_det += np.log(U[i, i])
            for j in range(i, M):
                s = 0.0
                for k in range(j, M):
                    s += Uinv[i, k] * Uinv[j, k]
                sigma[i, j] = s
                sigma[j, i] = s
        for i in range(M):
            s = 0.0
            for j in range(M):
                s += sigma[i, j] * PhiTt[act[j]]
            mu[i] = beta * s
        rss = 0.0
        for n in range(N):
            e = t[n]
            for j in range(M):
                e -= PhiT[act[j], n] * mu[j]
            rss += e * e
        amu = 0.0
        log_alpha = 0.0
        for i in range(M):
            amu += alpha[i] * (mu[i] * mu[i])
            log_alpha += np.log(alpha[i])
        L = 0.5 * (N * np.log(beta) - beta * rss - amu + log_alpha - 2.0 * log_det - N * LOG_2PI)
        return L, True

    @_jit
    def _nb_sq(B, PhiTt, M, Uinv, mu, beta, S, Q):
        """S, Q of every candidate from a fresh posterior (SequentialSparseBayes.refresh)."""
        Mc = PhiTt.shape[0]
        for m in range(Mc):
            w2 = 0.0
            bq = 0.0
            for j in range(M):
                w = 0.0
                for k in range(j + 1):
                    w += B[m, k] * Uinv[k, j]
                w2 += w * w
                bq += B[m, j] * mu[j]
            S[m] = beta - beta * beta * w2
            Q[m] = beta * (PhiTt[m] - bq)

    @_jit
    def _nb_l(alpha, s, q):
        return 0.5 * (np.log(alpha) - np.log(alpha + s) + q * q / (alpha + s))

    @_jit
    def _nb_extra(extra_n, extra_rss, beta):
        if extra_n == 0.0:
            return 0.0
        return 0.5 * (extra_n * np.log(beta) - beta * extra_rss - extra_n * LOG_2PI)

    @_jit
    def _nb_fit(Phi, t, act0, alpha0, beta, lo, hi, extra_n, extra_rss, max_iter, tol, fit_beta, beta_schedule):
        N, Mc = Phi.shape
        # -- normalise_columns: unit-norm candidates, stored transposed (row m = φ_m)
        PhiT = np.empty((Mc, N))
        scale = np.empty(Mc)
        usable = np.empty(Mc, dtype=np.bool_)
        nmax = 0.0
        for m in range(Mc):
            s = 0.0
            for n in range(N):
                s += Phi[n, m] * Phi[n, m]
            scale[m] = np.sqrt(s)
            nmax = max(nmax, scale[m])
        thr = 1e-12 * max(1.0, nmax)
        for m in range(Mc):
            usable[m] = scale[m] > thr
            if not usable[m]:
                scale[m] = 1.0
            for n in range(N):
                PhiT[m, n] = Phi[n, m] / scale[m]
        PhiTt = np.empty(Mc)
        for m in range(Mc):
            s = 0.0
            for n in range(N):
                s += PhiT[m, n] * t[n]
            PhiTt[m] = s
        # -- state (capacity Mc): B = Φ_candᵀ Φ_in, α, μ, Σ of the in-model bases
        M = act0.shape[0]
        act = np.empty(Mc, dtype=np.int64)
        alpha = np.empty(Mc)
        mu = np.empty(Mc)
        sigma = np.empty((Mc, Mc))
        B = np.empty((Mc, Mc))
        in_model = np.zeros(Mc, dtype=np.bool_)
        max_cos = np.zeros(Mc)
        S = np.empty(Mc)
        Q = np.empty(Mc)
        for j in range(M):
            a = act0[j]
            act[j] = a
            in_model[a] = True
            alpha[j] = alpha0[j] / (scale[a] * scale[a])
            for m in range(Mc):
                s = 0.0
                for n in range(N):
                    s += PhiT[m, n] * PhiT[a, n]
                B[m, j] = s
                max_cos[m] = max(max_cos[m], abs(s))
        # work space
        H = np.empty((Mc, Mc))
        U = np.empty((Mc, Mc))
        Uinv = np.empty((Mc, Mc))
        sig2 = np.empty((Mc, Mc))
        mu2 = np.empty(Mc)
        s_in = np.empty(Mc)
        q_in = np.empty(Mc)
        unrel = np.zeros(Mc, dtype=np.bool_)
        vec = np.empty(Mc)
        vec2 = np.empty(Mc)
        empty = (np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0), np.zeros((0, 0)))

        # -- refresh
        L, ok = _nb_posterior(PhiT, t, B, PhiTt, act, alpha, M, beta, H, U, Uinv, sigma, mu)
        if not ok:
            return 1, empty[0], empty[1], empty[2], empty[3], beta, 0.0, t.copy(), 0
        if M:
            _nb_sq(B, PhiTt, M, Uinv, mu, beta, S, Q)
        else:
            for m in range(Mc):
                S[m] = beta
                Q[m] = beta * PhiTt[m]
        fresh = True

        n_iter = 0
        for it in range(1, max_iter + 1):
            n_iter = it
            # ---------------- best_action (tol) ----------------
            kind = 0  # 0 none, 1 add, 2 re-estimate, 3 delete
            best_i = -1
            best_gain = 0.0
            best_alpha = 0.0
            for attempt in range(2):
                any_unrel = False
                for p in range(M):
                    d = sigma[p, p]
                    raw = 1.0 / d - alpha[p]
                    unrel[p] = raw <= 1e-8 / d
                    any_unrel = any_unrel or unrel[p]
                    s_in[p] = 1e-8 / d if unrel[p] else raw
                    q_in[p] = mu[p] / d
                if any_unrel and not fresh:
                    L, ok = _nb_posterior(PhiT, t, B, PhiTt, act, alpha, M, beta, H, U, Uinv, sigma, mu)
                    if not ok:
                        return 1, empty[0], empty[1], empty[2], empty[3], beta, 0.0, t.copy(), 0
                    if M:
                        _nb_sq(B, PhiTt, M, Uinv, mu, beta, S, Q)
                    else:
                        for m in range(Mc):
                            S[m] = beta
                            Q[m] = beta * PhiTt[m]
                    fresh = True
                    continue
                break
            have_best = False
            done = False
            if M:
                # delete: θ ≤ 0, reliable; argmax as np.argmax (first maximum, NaN wins)
                any_del = False
                dp = -1
                dg = 0.0
                for p in range(M):
                    sp, qp = s_in[p], q_in[p]
                    dele = (qp * qp - sp <= 0.0) and not unrel[p]
                    any_del = any_del or dele
                    g = -_nb_l(alpha[p], sp, qp) if dele else -np.inf
                    if dp < 0 or (dg == dg and (g > dg or g != g)):
                        dp, dg = p, g
                have_delete = False
                if any_del and M >= 1:
                    if dg > tol:
                        kind, best_i, best_gain, best_alpha = 3, act[dp], dg, np.inf
                        have_best = True
                        done = True
                    else:
                        have_delete = True
                if not done:
                    any_ok = False
                    rp = -1
                    rg = 0.0
                    ra = 0.0
                    for p in range(M):
                        sp, qp = s_in[p], q_in[p]
                        th = qp * qp - sp
                        a_new = sp * sp / (th if th > 0.0 else 1.0)
                        okp = th > 0.0 and not unrel[p] and a_new > 0.0 and np.isfinite(a_new)
                        any_ok = any_ok or okp
                        if okp:
                            g = _nb_l(a_new, sp, qp) - _nb_l(alpha[p], sp, qp)
                        else:
                            a_new = 1.0
                            g = -np.inf
                        if rp < 0 or (rg == rg and (g > rg or g != g)):
                            rp, rg, ra = p, g, a_new
                    if any_ok:
                        kind, best_i, best_gain, best_alpha = 2, act[rp], rg, ra
                        have_best = True
                    if have_delete and (not have_best or dg > best_gain):
                        kind, best_i, best_gain, best_alpha = 3, act[dp], dg, np.inf
                        have_best = True
            if not done:
                # add: out of the model, θ > 0, not in the span, not collinear
                ap = -1
                ag = 0.0
                for m in range(Mc):
                    if in_model[m] or not usable[m]:
                        continue
                    sm, qm = S[m], Q[m]
                    if not (qm * qm - sm > 0.0 and sm > S_REL_MIN * beta and max_cos[m] < COLLINEAR):
                        continue
                    r = qm * qm / sm
                    g = 0.5 * (r - 1.0 - np.log(r))
                    if ap < 0 or (ag == ag and (g > ag or g != g)):
                        ap, ag = m, g
                if ap >= 0 and (not have_best or ag > best_gain):
                    sm, qm = S[ap], Q[ap]
                    kind, best_i, best_gain, best_alpha = 1, ap, ag, sm * sm / (qm * qm - sm)
                    have_best = True
            if not have_best or not best_gain > 0.0:
                kind = 0
            # ---------------- apply ----------------
            acted = False
            if kind != 0 and best_gain > tol:
                acted = True
                if kind == 1:
                    i = best_i
                    a_i = best_alpha
                    Sii = 1.0 / (a_i + S[i])
                    mu_i = Sii * Q[i]
                    n_old = M
                    for m in range(Mc):  # the new column of Φ_candᵀ Φ_in
                        s = 0.0
                        for n in range(N):
                            s += PhiT[m, n] * PhiT[i, n]
                        B[m, n_old] = s
                        max_cos[m] = max(max_cos[m], abs(s))
                    act[n_old] = i
                    in_model[i] = True
                    M = n_old + 1
                    # vec = Sc = β Σ Φᵀφ_i (n_old), vec2 = e_m (Mc)
                    for k in range(n_old):
                        s = 0.0
                        for j in range(n_old):
                            s += sigma[k, j] * B[act[j], n_old]
                        vec[k] = beta * s
                    for m in range(Mc):
                        s = 0.0
                        for k in range(n_old):
                            s += B[m, k] * vec[k]
                        vec2[m] = beta * (B[m, n_old] - s)
                    for k in range(n_old):
                        for l in range(n_old):
                            sigma[k, l] += Sii * (vec[k] * vec[l])
                        sigma[k, n_old] = -Sii * vec[k]
                        sigma[n_old, k] = -Sii * vec[k]
                        mu[k] = mu[k] - mu_i * vec[k]
                    sigma[n_old, n_old] = Sii
                    mu[n_old] = mu_i
                    for m in range(Mc):
                        S[m] -= Sii * vec2[m] * vec2[m]
                        Q[m] -= mu_i * vec2[m]
                    alpha[n_old] = a_i
                else:
                    p = 0
                    while act[p] != best_i:
                        p += 1
                    if kind == 2:
                        d_alpha = best_alpha - alpha[p]
                        if d_alpha != 0.0:
                            for k in range(M):
                                vec[k] = sigma[k, p]
                            kappa = 1.0 / (vec[p] + 1.0 / d_alpha)
                            mu_j = mu[p]
                            for m in range(Mc):
                                s = 0.0
                                for k in range(M):
                                    s += B[m, k] * vec[k]
                                vec2[m] = beta * s
                            for k in range(M):
                                for l in range(M):
                                    sigma[k, l] -= kappa * (vec[k] * vec[l])
                            km = kappa * mu_j
                            for k in range(M):
                                mu[k] -= km * vec[k]
                            for m in range(Mc):
                                S[m] += kappa * vec2[m] * vec2[m]
                                Q[m] += km * vec2[m]
                            alpha[p] = best_alpha
                    else:
                        j = best_i
                        d = sigma[p, p]
                        s_j = 1.0 / d - alpha[p]
                        q_j = mu[p] / d
                        for k in range(M):
                            vec[k] = sigma[k, p]
                        mu_j = mu[p]
                        for m in range(Mc):
                            s = 0.0
                            for k in range(M):
                                s += B[m, k] * vec[k]
                            vec2[m] = beta * s
                        for k in range(M):
                            for l in range(M):
                                sigma[k, l] = sigma[k, l] - vec[k] * vec[l] / d
                        md = mu_j / d
                        for k in range(M):
                            mu[k] = mu[k] - md * vec[k]
                        for m in range(Mc):
                            S[m] += vec2[m] * vec2[m] / d
                            Q[m] += md * vec2[m]
                        # drop position p (order kept, as ``del active[p]``)
                        for k in range(p, M - 1):
                            act[k] = act[k + 1]
                            alpha[k] = alpha[k + 1]
                            mu[k] = mu[k + 1]
                            for m in range(Mc):
                                B[m, k] = B[m, k + 1]
                        for k in range(p, M - 1):
                            for l in range(M):
                                sigma[k, l] = sigma[k + 1, l]
                        for l in range(p, M - 1):
                            for k in range(M - 1):
                                sigma[k, l] = sigma[k, l + 1]
                        M -= 1
                        in_model[j] = False
                        for m in range(Mc):
                            c = 0.0
                            for k in range(M):
                                c = max(c, abs(B[m, k]))
                            max_cos[m] = c
                        S[j] = max(s_j, 0.0)
                        Q[j] = q_j
                L += best_gain
                fresh = False
            # ---------------- β (pooled_beta_update on one state) ----------------
            beta_gain = 0.0
            if fit_beta and (not acted or (beta_schedule and (it <= BETA_EVERY_UNTIL or it % BETA_EVERY == 0))):
                L_old = L + _nb_extra(extra_n, extra_rss, beta)
                g = 0.0
                rss = 0.0
                for k in range(M):
                    g += 1.0 - alpha[k] * sigma[k, k]
                for n in range(N):
                    e = t[n]
                    for k in range(M):
                        e -= PhiT[act[k], n] * mu[k]
                    rss += e * e
                nn = N + extra_n
                rss += extra_rss
                mackay = hi if rss <= 0.0 else max(nn - g, 1e-12) / rss
                em_den = rss + g / beta
                em = hi if em_den <= 0.0 else nn / em_den
                for trial in range(2):
                    b_new = mackay if trial == 0 else em
                    b_new = min(max(b_new, lo), hi)
                    if b_new == beta:
                        break
                    L_new, ok = _nb_posterior(PhiT, t, B, PhiTt, act, alpha, M, b_new, H, U, Uinv, sig2, mu2)
                    if not ok:
                        return 1, empty[0], empty[1], empty[2], empty[3], beta, 0.0, t.copy(), 0
                    L_tot = L_new + _nb_extra(extra_n, extra_rss, b_new)
                    if L_tot >= L_old:
                        beta = b_new
                        for k in range(M):
                            mu[k] = mu2[k]
                            for l in range(M):
                                sigma[k, l] = sig2[k, l]
                        if M:
                            _nb_sq(B, PhiTt, M, Uinv, mu, beta, S, Q)
                        else:
                            for m in range(Mc):
                                S[m] = beta
                                Q[m] = beta * PhiTt[m]
                        L = L_new
                        fresh = True
                        beta_gain = L_tot - L_old
                        break
            if not acted and beta_gain <= tol:
                break
        # ---------------- result() and residuals() ----------------
        if not fresh:
            L, ok = _nb_posterior(PhiT, t, B, PhiTt, act, alpha, M, beta, H, U, Uinv, sigma, mu)
            if not ok:
                return 1, empty[0], empty[1], empty[2], empty[3], beta, 0.0, t.copy(), 0
        order = np.argsort(act[:M])
        act_s = np.empty(M, dtype=np.int64)
        alpha_r = np.empty(M)
        mu_r = np.empty(M)
        sigma_r = np.empty((M, M))
        for a in range(M):
            pa = order[a]
            ca = act[pa]
            act_s[a] = ca
            sc = scale[ca]
            alpha_r[a] = alpha[pa] * (sc * sc)
            mu_r[a] = mu[pa] / sc
            for b in range(M):
                pb = order[b]
                sigma_r[a, b] = sigma[pa, pb] / (sc * scale[act[pb]])
        res = np.empty(N)
        for n in range(N):
            e = t[n]
            for k in range(M):
                e -= PhiT[act[k], n] * mu[k]
            res[n] = e
        return 0, act_s, alpha_r, mu_r, sigma_r, beta, L, res, n_iter


# ======================================================================================
# Estimators
# ======================================================================================
_DOC_COMMON = """
    kernel : "rbf" or sbrl.kernels.Kernel, default="rbf"
        ``"rbf"`` builds ``RBFKernel(gamma, bounds)``. A Kernel instance (e.g. a
        ProductKernel) is used as is, and then ``gamma`` and ``bounds`` are ignored — as with a
        callable kernel in scikit-learn's SVR.
    gamma : float, default=1.0
        RBF width γ in k(x, x') = exp(−γ‖x̃ − x̃'‖²) (no factor ½; EMRVR's convention).
    bounds : None or (lower, upper), default=None
        Known input ranges; inputs are normalised to [0, 1] by them before the kernel
        (the dissertation's "RBF kernel with normalized input"). None: raw inputs.
    bias : bool, default=False
        Add a constant basis φ₀(x) = 1 as a candidate (its weight is ``intercept_``). Off by
        default: the dissertation's Q approximators are f(x) = Σ w_n k(x, x_n), which decay to
        0 away from the data.
"""

_DOC_SEQUENTIAL_STOP = """    max_iter : int, default=100
        Maximum number of iterations, one action each (the dissertation: 100).
    tol : float, default=1e-5
        Stop when no action raises the log evidence L by more than ``tol`` (nats), the β
        re-estimate included (the dissertation's tolerance 1e-5). This is stricter than the
        reference implementation's "best action is a re-estimate with |Δ log α| < 1e-3"
        rule; ``max_iter`` bounds the run either way.
"""


class RVM(BaseRVM):
    __doc__ = (
        """Relevance vector machine regression, fast sequential marginal likelihood
    (Tipping & Faul 2003; dissertation section 2.5).

    Every training input x_n is a candidate basis φ_n(x) = k(x, x_n) (plus a bias if
    ``bias=True``). Starting from the empty model, each iteration adds, re-estimates or
    deletes the one basis whose change raises the log evidence L most; the noise precision
    β is re-estimated (eq. 2.14). The first add is the candidate with the largest
    normalised |φᵀt| at its optimal α — the paper's initialisation.

    Parameters
    ----------"""
        + _DOC_COMMON
        + _DOC_SEQUENTIAL_STOP
        + """    beta_init : float or None, default=None
        Starting noise precision; None: 1 / (0.1 · std(y))².
    fit_beta : bool, default=True
        Re-estimate β (False keeps ``beta_init``).

    Attributes
    ----------
    relevance_vectors_ : (k, d) the inputs kept as bases (in training-row order)
    relevance_indices_ : (k,) their rows in the training data (X, then initial_basis)
    coef_ : (k,) posterior mean weights μ; ``alpha_`` (k,) their precisions α
    intercept_, intercept_alpha_ : the bias weight and its α (0.0 and inf when not in the model)
    sigma_ : posterior covariance Σ of (coef_, intercept_) (eq. 2.11), (k+1, k+1) with bias
    beta_ : noise precision β;  n_iter_ : iterations run
    log_marginal_likelihood_ : final L (eq. 2.13);  scores_ : L after each iteration
    """
    )

    _snapshot_attrs = BaseRVM._snapshot_attrs + ("relevance_indices_",)

    def __init__(
        self,
        kernel="rbf",
        gamma: float = 1.0,
        bounds=None,
        bias: bool = False,
        max_iter: int = 100,
        tol: float = 1e-5,
        beta_init: Optional[float] = None,
        fit_beta: bool = True,
    ):
        self.kernel = kernel
        self.gamma = gamma
        self.bounds = bounds
        self.bias = bias
        self.max_iter = max_iter
        self.tol = tol
        self.beta_init = beta_init
        self.fit_beta = fit_beta

    def fit(self, X: Any, y: Any, initial_basis: Any = None, initial_targets: Any = None) -> "RVM":
        """Fit on (X, y). ``initial_basis`` (k, d) with ``initial_targets`` (k,) are the
        transfer step of Algorithm 2: those inputs are appended to the training data and
        start in the model (each at its single-basis optimal α); like any basis they may be
        deleted later."""
        check_hyper(self)
        kern = resolve_kernel(self)
        X = check_X(X, n_features=kernel_features(kern), estimator=self)
        y = check_y(y, X.shape[0])
        n_init = 0
        if initial_basis is not None:
            Xb = check_X(initial_basis, "initial_basis", n_features=X.shape[1], estimator=self)
            if initial_targets is None:
                raise ValueError("initial_targets is required with initial_basis")
            tb = check_y(initial_targets, Xb.shape[0], "initial_targets", "initial_basis")
            X, y, n_init = np.vstack([X, Xb]), np.concatenate([y, tb]), Xb.shape[0]
        elif initial_targets is not None:
            raise ValueError("initial_targets given without initial_basis")
        N = X.shape[0]
        beta0 = _check_beta_init(self.beta_init, y)
        Phi = kern(X, X)
        if self.bias:
            Phi = np.hstack([Phi, np.ones((N, 1))])
        with single_threaded_blas():
            st = SequentialSparseBayes(
                Phi, y, beta0, active=range(N - n_init, N), beta_limits=beta_limits(y), copy=False
            )
            del Phi  # the state keeps the normalised copy
            n_iter, path, _ = maximise_evidence([st], int(self.max_iter), float(self.tol), fit_beta=bool(self.fit_beta))
            act, alpha, mu, sigma, post = st.result()
        self.kernel_ = kern
        self.n_features_in_ = X.shape[1]
        _store_solution(self, X, act, alpha, mu, sigma, N)
        self.beta_ = st.beta
        self.n_iter_ = n_iter
        self.log_marginal_likelihood_ = post.log_evidence
        self.scores_ = np.asarray(path)
        return self


def _check_beta_init(beta_init: Any, t: np.ndarray) -> float:
    if beta_init is None:
        lo, hi = beta_limits(t)
        return float(np.clip(initial_beta(t), lo, hi))
    b = float(beta_init)
    if not np.isfinite(b) or b <= 0:
        raise ValueError(f"beta_init must be a finite number > 0 (got {beta_init!r})")
    return b


def _store_solution(est: Any, X: np.ndarray, act: np.ndarray, alpha, mu, sigma, n_kernel: int) -> None:
    """Split the sorted in-model columns into kernel bases (index < n_kernel) and the bias
    (index n_kernel), and set the learned attributes; Σ is laid out as (coef_, intercept_)."""
    kmask = act < n_kernel
    est.relevance_indices_ = act[kmask]
    est.relevance_vectors_ = X[act[kmask]]
    est.coef_ = mu[kmask]
    est.alpha_ = alpha[kmask]
    if est.bias:
        k = int(kmask.sum())
        full = np.zeros((k + 1, k + 1))
        full[:k, :k] = sigma[np.ix_(kmask, kmask)]
        if np.any(~kmask):
            b = int(np.flatnonzero(~kmask)[0])
            full[:k, k] = full[k, :k] = sigma[kmask, b]
            full[k, k] = sigma[b, b]
            est.intercept_ = float(mu[b])
            est.intercept_alpha_ = float(alpha[b])
        else:
            est.intercept_, est.intercept_alpha_ = 0.0, np.inf
        est.sigma_ = full
    else:
        est.sigma_ = sigma
        est.intercept_, est.intercept_alpha_ = 0.0, np.inf


class FixedBasisRVM(BaseRVM):
    __doc__ = (
        """Fixed-basis RVM, fRVM (dissertation section 6.2.1).

    The bases φ_j(x) = k(x, b_j) for the rows b_j of ``basis`` (e.g. the relevance vectors
    found in practice) are given and never change; only the hyperparameters are iterated
    with the updates the dissertation lists:
        μ = βΣΦᵀt,  Σ = (βΦᵀΦ + A)⁻¹ (eq. 2.11);  γ_i = 1 − α_iΣ_ii,  α_i ← γ_i/μ_i²,
        β ← (N − Σγ_i)/‖t − Φμ‖²  (eq. 2.14).
    A basis whose α exceeds ALPHA_CAP = 1e12 (in unit-norm column units) is switched off: its
    weight is 0 and its α is reported as inf, but it stays in ``relevance_vectors_`` (which
    always equals ``basis``); ``active_`` marks the bases still on. Chapter 6 counts "active
    RVs" as |w| > 1e-5, which a caller can take from ``coef_``.

    Parameters
    ----------
    basis : (k, d) array-like
        The fixed basis inputs (required by ``fit``)."""
        + _DOC_COMMON
        + """    max_iter : int, default=100
        Maximum number of iterations of eq. 2.11 + 2.14 (chapter 6 uses 10 in fRVM-RL).
    tol : float, default=1e-5
        Stop when an iteration changes the log evidence by at most ``tol`` (nats).
    beta_init, fit_beta : as :class:`RVM`.

    Attributes: as :class:`RVM` (``relevance_vectors_`` is the basis), plus ``active_`` (k,).
    """
    )

    _snapshot_attrs = BaseRVM._snapshot_attrs + ("active_",)

    def __init__(
        self,
        basis=None,
        kernel="rbf",
        gamma: float = 1.0,
        bounds=None,
        bias: bool = False,
        max_iter: int = 100,
        tol: float = 1e-5,
        beta_init: Optional[float] = None,
        fit_beta: bool = True,
    ):
        self.basis = basis
        self.kernel = kernel
        self.gamma = gamma
        self.bounds = bounds
        self.bias = bias
        self.max_iter = max_iter
        self.tol = tol
        self.beta_init = beta_init
        self.fit_beta = fit_beta

    def fit(self, X: Any, y: Any) -> "FixedBasisRVM":
        check_hyper(self)
        if self.basis is None:
            raise ValueError("basis is None: FixedBasisRVM needs the (k, d) basis inputs")
        kern = resolve_kernel(self)
        X = check_X(X, n_features=kernel_features(kern), estimator=self)
        y = check_y(y, X.shape[0])
        basis = check_X(self.basis, "basis", n_features=X.shape[1], allow_empty=True, estimator=self)
        N, k = X.shape[0], basis.shape[0]
        Phi = kern(X, basis) if k else np.zeros((N, 0))
        if self.bias:
            Phi = np.hstack([Phi, np.ones((N, 1))])
        with single_threaded_blas():
            return self._fit_fixed(kern, X, y, basis, Phi)

    def _fit_fixed(self, kern, X, y, basis, Phi) -> "FixedBasisRVM":
        N, k = X.shape[0], basis.shape[0]
        Phin, scale, usable = normalise_columns(Phi)
        PhiTPhi, PhiTt = Phin.T @ Phin, Phin.T @ y
        lo, hi = beta_limits(y)
        beta = _check_beta_init(self.beta_init, y)
        # start: each basis at its single-basis optimum (as the RVM's initial bases)
        denom = PhiTt**2 - 1.0 / beta
        alpha = np.where(denom > 0, 1.0 / np.where(denom > 0, denom, 1.0), INIT_ALPHA_MAX)
        alpha[~usable] = np.inf

        def post_of(alpha, beta):
            on = np.isfinite(alpha)
            return on, posterior(Phin[:, on], y, alpha[on], beta, PhiTPhi[np.ix_(on, on)], PhiTt[on])

        on, post = post_of(alpha, beta)
        path = [post.log_evidence]
        n_iter = 0
        for it in range(1, int(self.max_iter) + 1):
            n_iter = it
            # eq. 2.14: γ_i = 1 − α_i Σ_ii, α_i ← γ_i / μ_i², β ← (N − Σγ)/‖t − Φμ‖²
            a_on = alpha[on]
            gam = 1.0 - a_on * np.diag(post.sigma)
            with np.errstate(divide="ignore", invalid="ignore"):
                a_new = np.where((gam > 0) & (post.mu != 0), gam / post.mu**2, np.inf)
            a_new[a_new > ALPHA_CAP] = np.inf  # switched off for good
            alpha[on] = a_new
            if self.fit_beta:
                b_new = hi if post.residual_ss <= 0 else max(N - float(np.sum(gam)), 1e-12) / post.residual_ss
                beta = float(np.clip(b_new, lo, hi))
            L_prev = path[-1]
            on, post = post_of(alpha, beta)
            path.append(post.log_evidence)
            if abs(path[-1] - L_prev) <= float(self.tol):
                break
        # learned attributes in raw units, all bases kept (switched-off ones at 0 / inf)
        M = Phi.shape[1]
        mu = np.zeros(M)
        sigma = np.zeros((M, M))
        mu[on] = post.mu / scale[on]
        sigma[np.ix_(on, on)] = post.sigma / np.outer(scale[on], scale[on])
        alpha_raw = np.where(on, alpha * scale**2, np.inf)
        self.kernel_ = kern
        self.n_features_in_ = X.shape[1]
        self.relevance_vectors_ = basis.copy()
        self.coef_ = mu[:k]
        self.alpha_ = alpha_raw[:k]
        self.active_ = on[:k].copy()
        if self.bias:
            self.intercept_, self.intercept_alpha_ = float(mu[k]), float(alpha_raw[k])
        else:
            self.intercept_, self.intercept_alpha_ = 0.0, np.inf
        self.sigma_ = sigma
        self.beta_ = beta
        self.n_iter_ = n_iter
        self.log_marginal_likelihood_ = post.log_evidence
        self.scores_ = np.asarray(path)
        return self
