"""Relevance vector machine regression: the batch :class:`RVM` (fast sequential marginal
likelihood, Tipping & Faul 2003; dissertation section 2.5) and the fixed-basis
:class:`FixedBasisRVM` (fRVM, section 6.2.1).

The algorithm itself is :mod:`sbrl.fa.sequential` (one implementation, shared with the
online RVMs); the closed-form posterior is :mod:`sbrl.fa.posterior`. This module holds the
estimators: their parameters, input checks and learned attributes.
"""

from __future__ import annotations

import warnings
from typing import Any, Optional

import numpy as np
from numba import njit
from sklearn.exceptions import ConvergenceWarning

from ._base import BaseRVM, kernel_features, resolve_kernel, single_threaded_blas
from ._validation import check_hyper, check_X, check_y
from .posterior import beta_limits, clipped_initial_beta, posterior
from .sequential import DEFAULT_MAX_COSINE, INIT_ALPHA_MAX, SparseBayesState, maximise_evidence, normalise_columns

__all__ = ["RVM", "FixedBasisRVM"]

#: The library's iteration bound: high enough that fits end by the stopping rule (Friedman
#: #1 at N = 5000 converges in a few thousand iterations). The dissertation's "maximum 100
#: iterations" is set explicitly in the chapter configs (conf/fa/*.yaml).
DEFAULT_MAX_ITER = 100_000
#: FixedBasisRVM: a basis whose α exceeds this (normalised units) is switched off.
ALPHA_CAP = 1e12

_DOC_COMMON = """
    kernel : "rbf" or sbrl.kernels.Kernel, default="rbf"
        ``"rbf"`` builds ``RBFKernel(gamma, bounds)``. A Kernel instance (e.g. a
        ProductKernel) is used as is, and then ``gamma`` and ``bounds`` are ignored — as with a
        callable kernel in scikit-learn's SVR.
    gamma : float, default=1.0
        RBF width γ in k(x, x') = exp(−γ‖x̃ − x̃'‖²) (no factor ½; EMRVR's convention).
    bounds : None or (lower, upper), default=None
        Known input ranges. Each input is standardised by the moments of the uniform
        distribution on its bounds, x̃ = (x − centre)·√12/(upper − lower), before the kernel
        (the dissertation's "RBF kernel with normalized input"; see sbrl.kernels). None: raw
        inputs.
    bias : bool, default={bias_default}
        A constant basis φ₀(x) = 1 is a candidate (its weight is ``intercept_``), as in
        section 2.5, f(x) = Σ w_n k(x, x_n) + b, and in Tipping's RVM. The ``max_cosine``
        test never blocks it.{bias_note}
    max_cosine : float in (0, 1], default=1 − 1e-9
        The near-duplicate guard: a candidate basis is not added while the cosine between
        its column and an in-model basis's column over the training inputs,
        |φ_mᵀφ_j| / (‖φ_m‖‖φ_j‖) with φ_m = (k(x_1, x_m), …, k(x_N, x_m)), exceeds it. The
        default refuses only copies equal to rounding (repeated inputs), which add no
        direction to the model; bases numerically in the span of the model are refused
        regardless, and every action is checked on the exact evidence. The reference
        implementation's alignment test is 1 − 1e-3 (``sbrl.fa.sequential.REFERENCE_MAX_COSINE``,
        what the chapter configs use); it narrows the model class and, on the Friedman
        benchmarks, costs evidence and test error (``sbrl.fa.sequential``, "Near-duplicate
        bases"). 1 disables the test.
"""


def doc_common(bias_default: bool = True, bias_note: str = "") -> str:
    """The parameters' documentation shared by the RVM estimators."""
    return _DOC_COMMON.format(bias_default=bias_default, bias_note=bias_note)


_DOC_STOP = """    max_iter : int, default=100000
        Maximum number of iterations, one action each; a fit that reaches it has not
        converged (``converged_`` is False and a ConvergenceWarning is issued). The
        dissertation's 100 is set in the chapter configs.
    tol : float, default=1e-5
        The α loop stops when no action raises the log evidence L by more than ``tol``
        (nats), or when the best action is a re-estimate changing log α by less than 1e-3
        (the reference stopping rule; deletions worth more than ``tol`` are taken first);
        the fit stops when, in addition, the β update gains at most ``tol``. The
        dissertation's tolerance is 1e-5.
    beta_schedule : {"converged", "reference"}, default="converged"
        When β is re-estimated: "converged", each time the α loop has converged at the
        current β (from the empty model, the intermediate loops at a coarser tolerance);
        "reference", every iteration for the first 10, then every 5th (Tipping's
        SparseBayes). See :mod:`sbrl.fa.sequential` for why "converged" is the default.
"""


def _warn_unconverged(est: Any, more: str = "") -> None:
    """The ConvergenceWarning of a fit stopped by ``max_iter``."""
    warnings.warn(
        f"{type(est).__name__} stopped at max_iter={est.max_iter} before its stopping rule was met; "
        f"raise max_iter for a converged fit (converged_ is False){'; ' + more if more else ''}.",
        ConvergenceWarning, stacklevel=3)


class RVM(BaseRVM):
    __doc__ = (
        """Relevance vector machine regression by fast sequential marginal-likelihood
    maximisation (Tipping & Faul 2003; dissertation section 2.5).

    Every training input x_n is a candidate basis φ_n(x) = k(x, x_n) (plus the bias). Starting
    from the empty model, each iteration adds, re-estimates or deletes the one basis whose
    change raises the log evidence L most, every action checked on the exact evidence; the
    noise precision β is re-estimated by eq. 2.14 (see :mod:`sbrl.fa.sequential`). The first
    add is the candidate with the largest normalised |φᵀt| at its optimal α — the paper's
    initialisation.

    The fit ends in a local maximum of L. With a wide kernel many candidates are nearly
    collinear, and which maximum the one-basis-at-a-time path reaches can then depend on
    rounding: on Friedman #2 and #3, initial β's a relative 1e-12 apart end up to 31 nats
    apart (``bench/bench_friedman.py``, whose results also compare these optima with EM's).

    Parameters
    ----------"""
        + doc_common()
        + _DOC_STOP
        + """    beta_init : float or None, default=None
        Starting noise precision; None: 1 / (0.1 · std(y))² (the reference's start).
    fit_beta : bool, default=True
        Re-estimate β (False keeps ``beta_init``).
    n_init : int, default=1
        Number of starts; the fit with the highest log evidence is kept (as scikit-learn's
        ``GaussianMixture(n_init=...)``). The first is the paper's initialisation; start k
        (k = 2, …) begins instead from the candidate ranked k-th by that criterion (the
        normalised |φᵀt|, with any ``initial_basis`` in every start). A fit costs about
        ``n_init`` times as much; on the Friedman benchmarks five starts reach the evidence of
        EM's RVM on 88–100 of 100 draws, one start on 66–97 (``bench/bench_friedman.py``).

    Attributes
    ----------
    relevance_vectors_ : (k, d) the inputs kept as bases (in training-row order)
    relevance_indices_ : (k,) their rows in the training data (X, then initial_basis)
    coef_ : (k,) posterior mean weights μ; ``alpha_`` (k,) their precisions α
    intercept_, intercept_alpha_ : the bias weight and its α (0.0 and inf when not in the model)
    sigma_ : posterior covariance Σ of (coef_, intercept_) (eq. 2.11), (k+1, k+1) with bias
    beta_ : noise precision β;  n_iter_ : iterations run;  converged_ : the stopping rule ended it
    log_marginal_likelihood_ : final L (eq. 2.13), evaluated in the least-squares form
        (accurate to rounding);  scores_ : the tracked L after each iteration (its last
        entry can differ from it in the 6th digit on a near-collinear model)
    init_evidences_ : (n_init,) the final L of every start (the kept one is their maximum;
        ``n_iter_``, ``converged_``, ``scores_`` and ``diagnostics_`` are the kept start's)
    diagnostics_ : counts of tracked-vs-fresh evidence disagreements, jittered
        factorisations and refused actions
    """
    )

    _snapshot_attrs = BaseRVM._snapshot_attrs + ("relevance_indices_", "converged_")

    def __init__(
        self,
        kernel="rbf",
        gamma: float = 1.0,
        bounds=None,
        bias: bool = True,
        max_iter: int = DEFAULT_MAX_ITER,
        tol: float = 1e-5,
        beta_init: Optional[float] = None,
        fit_beta: bool = True,
        beta_schedule: str = "converged",
        max_cosine: float = DEFAULT_MAX_COSINE,
        n_init: int = 1,
    ):
        self.kernel = kernel
        self.gamma = gamma
        self.bounds = bounds
        self.bias = bias
        self.max_iter = max_iter
        self.tol = tol
        self.beta_init = beta_init
        self.fit_beta = fit_beta
        self.beta_schedule = beta_schedule
        self.max_cosine = max_cosine
        self.n_init = n_init

    def fit(self, X: Any, y: Any, initial_basis: Any = None, initial_targets: Any = None) -> "RVM":
        """Fit on (X, y). ``initial_basis`` (k, d) with ``initial_targets`` (k,) are the
        transfer step of Algorithm 2: those inputs are appended to the training data and
        start in the model (each at its single-basis optimal α); like any basis they may be
        deleted later."""
        check_hyper(self)
        kern = resolve_kernel(self)
        X = check_X(X, n_features=kernel_features(kern), estimator=self)
        y = check_y(y, X.shape[0])
        n_transfer = 0
        if initial_basis is not None:
            Xb = check_X(initial_basis, "initial_basis", n_features=X.shape[1], estimator=self)
            if initial_targets is None:
                raise ValueError("initial_targets is required with initial_basis")
            tb = check_y(initial_targets, Xb.shape[0], "initial_targets", "initial_basis")
            X, y, n_transfer = np.vstack([X, Xb]), np.concatenate([y, tb]), Xb.shape[0]
        elif initial_targets is not None:
            raise ValueError("initial_targets given without initial_basis")
        N = X.shape[0]
        Phi, exempt = design_matrix(kern(X, X), self.bias)
        start = range(N - n_transfer, N)
        Phi, scale, usable = normalise_columns(Phi, copy=False)  # in place, shared by the starts
        with single_threaded_blas():
            best, L = None, []  # only the best fit so far is kept
            for extra in _extra_starts(Phi, y, usable, start, self.n_init):
                fit = self._fit_from(Phi, y, list(start) + extra, exempt, (scale, usable), n_transfer == 0)
                L.append(fit[0].evidence_direct())
                if best is None or L[-1] > max(L[:-1]):  # the first of equal maxima
                    best = fit
                del fit
        L = np.asarray(L)
        st, n_iter, converged, path = best
        act, alpha, mu, sigma = st.result()
        self.kernel_ = kern
        self.n_features_in_ = X.shape[1]
        store_solution(self, X, act, alpha, mu, sigma, N)
        self.beta_ = st.beta
        self.n_iter_ = n_iter
        self.converged_ = bool(converged)
        self.log_marginal_likelihood_ = float(L.max())
        self.init_evidences_ = L
        self.scores_ = np.asarray(path)
        self.diagnostics_ = st.diagnostics
        if not converged:
            _warn_unconverged(self)
        return self

    def _fit_from(self, Phin, y, active, exempt, normalised, cold_start):
        """One run of the sequential algorithm on the unit-norm candidates ``Phin`` (with their
        ``normalised`` = (norms, usable)) from the bases ``active`` (``cold_start``: no transfer
        bases, so the start's β₀ is arbitrary): (state, iterations, converged, path of L)."""
        st = SparseBayesState(Phin, y, clipped_initial_beta(self.beta_init, y), beta_limits(y), active=active,
                              exempt=exempt, max_cosine=self.max_cosine, normalised=normalised)
        n_iter, converged, path = maximise_evidence(
            [st], int(self.max_iter), float(self.tol), bool(self.fit_beta), self.beta_schedule, record=True,
            cold_start=cold_start)
        return st, n_iter, converged, path


def _extra_starts(Phin, y, usable, start, n_init):
    """The added bases of each start: none for the first (the paper's initialisation picks
    its first add), then [j] for the candidates j ranked 2nd, 3rd, … by the normalised
    |φ_jᵀt| (unit-norm columns ``Phin``; the ranking of the first add's gain, Tipping & Faul
    sec. 4), skipping the bases every start holds. Fewer starts when fewer candidates."""
    if n_init == 1:
        return [[]]
    score = np.abs(y @ Phin)
    score[~usable] = -np.inf
    score[list(start)] = -np.inf
    ranked = [int(j) for j in np.argsort(-score, kind="stable") if np.isfinite(score[j])]
    return [[]] + [[j] for j in ranked[1:n_init]]


def design_matrix(K: np.ndarray, bias: bool):
    """The candidates' columns [K | 1] (C order, for the sequential algorithm) and the mask
    of the columns exempt from the ``max_cosine`` test (the bias)."""
    N, k = K.shape
    if bias:
        Phi = np.empty((N, k + 1))
        Phi[:, :k] = K
        Phi[:, k] = 1.0
    else:
        Phi = np.ascontiguousarray(K)
    exempt = np.zeros(Phi.shape[1], dtype=bool)
    exempt[k:] = True
    return Phi, exempt


def store_solution(est: Any, X: np.ndarray, act: np.ndarray, alpha, mu, sigma, n_kernel: int) -> None:
    """Split the sorted in-model columns into kernel bases (index < n_kernel) and the bias
    (index n_kernel), and set the learned attributes; Σ is laid out as (coef_, intercept_)."""
    (est.relevance_indices_, est.relevance_vectors_, est.coef_, est.alpha_, est.sigma_, intercept,
     intercept_alpha) = _split_solution(X, act, alpha, mu, sigma, n_kernel, bool(est.bias))
    est.intercept_, est.intercept_alpha_ = float(intercept), float(intercept_alpha)


@njit(cache=True)
def _split_solution(X, act, alpha, mu, sigma, n_kernel, bias):
    """:func:`store_solution`'s arrays (one compiled call: the online RVM stores a solution per
    sample): the kernel bases' indices, inputs, μ and α, Σ laid out as (kernel bases, bias)
    (Σ itself without ``bias``), the bias weight and its α (0 and ∞ if it is not in the
    model). Copies only."""
    M = act.shape[0]
    k = 0
    for i in range(M):
        if act[i] < n_kernel:
            k += 1
    idx = np.empty(k, dtype=np.int64)  # positions of the kernel bases among the in-model columns
    b = -1  # position of the bias
    c = 0
    for i in range(M):
        if act[i] < n_kernel:
            idx[c] = i
            c += 1
        elif b < 0:
            b = i
    rows = np.empty(k, dtype=np.int64)
    coef = np.empty(k)
    alpha_k = np.empty(k)
    rv = np.empty((k, X.shape[1]))
    for c in range(k):
        rows[c] = act[idx[c]]
        coef[c] = mu[idx[c]]
        alpha_k[c] = alpha[idx[c]]
        rv[c] = X[rows[c]]
    intercept, intercept_alpha = 0.0, np.inf
    if not bias:
        return rows, rv, coef, alpha_k, sigma, intercept, intercept_alpha
    full = np.zeros((k + 1, k + 1))
    for i in range(k):
        for j in range(k):
            full[i, j] = sigma[idx[i], idx[j]]
    if b >= 0:
        for i in range(k):
            full[i, k] = sigma[idx[i], b]
            full[k, i] = sigma[idx[i], b]
        full[k, k] = sigma[b, b]
        intercept, intercept_alpha = mu[b], alpha[b]
    return rows, rv, coef, alpha_k, full, intercept, intercept_alpha


class FixedBasisRVM(BaseRVM):
    __doc__ = (
        """Fixed-basis RVM, fRVM (dissertation section 6.2.1).

    The bases φ_j(x) = k(x, b_j) for the rows b_j of ``basis`` (e.g. the relevance vectors
    found in practice) are given and never change; only the hyperparameters are iterated,
    with the updates the dissertation lists (all bases at once):
        μ = βΣΦᵀt,  Σ = (βΦᵀΦ + A)⁻¹ (eq. 2.11);  γ_i = 1 − α_iΣ_ii,  α_i ← γ_i/μ_i²,
        β ← (N − Σγ_i)/‖t − Φμ‖²  (eq. 2.14).
    A basis whose α exceeds ALPHA_CAP = 1e12 (in unit-norm column units) is switched off: its
    weight is 0 and its α is reported as inf, but it stays in ``relevance_vectors_`` (which
    always equals the basis); ``active_`` marks the bases still on. A basis whose column is
    more aligned than ``max_cosine`` with an earlier one (the bias first) is off from the
    start. Chapter 6 counts "active RVs" as |w| > 1e-5, which a caller can take from
    ``coef_``.

    Parameters
    ----------
    basis : (k, d) array-like or None, default=None
        The fixed basis inputs; None: the training inputs (every sample a basis, as the
        full RVM's candidates)."""
        + doc_common()
        + """    max_iter : int, default=100000
        Maximum number of iterations of eq. 2.11 + 2.14 (chapter 6 uses 10 in fRVM-RL); a
        fit that reaches it warns (ConvergenceWarning).
    tol : float, default=1e-5
        Converged when an iteration changes the log evidence by at most ``tol`` (nats).
    beta_init, fit_beta : as :class:`RVM`.

    Attributes: as :class:`RVM` (``relevance_vectors_`` is the basis), plus ``active_`` (k,).
    """
    )

    _snapshot_attrs = BaseRVM._snapshot_attrs + ("active_", "converged_")

    def __init__(
        self,
        basis=None,
        kernel="rbf",
        gamma: float = 1.0,
        bounds=None,
        bias: bool = True,
        max_iter: int = DEFAULT_MAX_ITER,
        tol: float = 1e-5,
        beta_init: Optional[float] = None,
        fit_beta: bool = True,
        max_cosine: float = DEFAULT_MAX_COSINE,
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
        self.max_cosine = max_cosine

    def fit(self, X: Any, y: Any) -> "FixedBasisRVM":
        check_hyper(self)
        kern = resolve_kernel(self)
        X = check_X(X, n_features=kernel_features(kern), estimator=self)
        y = check_y(y, X.shape[0])
        if self.basis is None:
            basis = X.copy()
        else:
            basis = check_X(self.basis, "basis", n_features=X.shape[1], allow_empty=True, estimator=self)
        N, k = X.shape[0], basis.shape[0]
        K = kern(X, basis) if k else np.zeros((N, 0))
        Phi, _ = design_matrix(K, self.bias)
        with single_threaded_blas():
            return self._fit_fixed(kern, X, y, basis, Phi)

    def _fit_fixed(self, kern, X, y, basis, Phi) -> "FixedBasisRVM":
        N, k = X.shape[0], basis.shape[0]
        Phin, scale, usable = normalise_columns(Phi)
        PhiTt = Phin.T @ y
        lo, hi = beta_limits(y)
        beta = clipped_initial_beta(self.beta_init, y)
        # start: each basis at its single-basis optimum (as the RVM's initial bases)
        denom = PhiTt**2 - 1.0 / beta
        alpha = np.where(denom > 0, 1.0 / np.where(denom > 0, denom, 1.0), INIT_ALPHA_MAX)
        alpha[~usable] = np.inf
        alpha[_aligned(Phin, usable, float(self.max_cosine), self.bias)] = np.inf

        def post_of(alpha, beta):
            on = np.isfinite(alpha)
            return on, posterior(Phin[:, on], y, alpha[on], beta)

        on, post = post_of(alpha, beta)
        path = [post.log_evidence]
        n_iter, converged = 0, False
        for it in range(1, int(self.max_iter) + 1):
            n_iter = it
            # eq. 2.14: γ_i = 1 − α_i Σ_ii, α_i ← γ_i / μ_i², β ← (N − Σγ)/‖t − Φμ‖²
            gam = post.gamma
            with np.errstate(divide="ignore", invalid="ignore"):
                a_new = np.where((gam > 0) & (post.mu != 0), gam / post.mu**2, np.inf)
            a_new[a_new > ALPHA_CAP] = np.inf  # switched off for good
            alpha[on] = a_new
            if self.fit_beta:
                b_new = hi if post.residual_ss <= 0 else max(N - float(np.sum(gam)), 1e-12) / post.residual_ss
                beta = float(np.clip(b_new, lo, hi))
            on, post = post_of(alpha, beta)
            path.append(post.log_evidence)
            if abs(path[-1] - path[-2]) <= float(self.tol):
                converged = True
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
        self.converged_ = converged
        self.log_marginal_likelihood_ = post.log_evidence
        self.scores_ = np.asarray(path)
        if not converged:
            _warn_unconverged(self)
        return self


def _aligned(Phin: np.ndarray, usable: np.ndarray, max_cosine: float, bias: bool) -> np.ndarray:
    """The bases switched off by the ``max_cosine`` test: taken in order (the bias, the
    last column, first), a basis whose unit column is more aligned than ``max_cosine`` with
    a basis already kept is off."""
    M = Phin.shape[1]
    off = np.zeros(M, dtype=bool)
    if max_cosine >= 1.0 or M < 2:
        return off
    cos = np.abs(Phin.T @ Phin)
    order = ([M - 1] if bias else []) + list(range(M - 1 if bias else M))
    kept = np.zeros(M, dtype=bool)
    for j in order:
        if not usable[j]:
            continue
        if kept.any() and cos[j, kept].max() > max_cosine:
            off[j] = True
        else:
            kept[j] = True
    return off
