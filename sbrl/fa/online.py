"""Online RVM (oRVM) and buffered online RVM (boRVM), dissertation section 3.1–3.1.1.

The batch RVM needs the kernel matrix of all N samples seen, O(N²) memory. The online RVM
keeps only the samples that matter: the relevance vectors and, for boRVM, a buffer of
``l = buffer_size`` non-RV candidates. For each new sample (x, t):

1. **Incremental step** — append x to the stored inputs and grow the stored kernel matrix by
   one row and column, φ_ji = k(x_j, x) (section 3.1, "Incremental step").
2. Run the fast sequential marginal-likelihood algorithm (:mod:`sbrl.fa.rvm`) on the stored
   samples, warm-started from the current RVs, their α and β; every stored sample is a
   candidate basis.
3. **Decremental step** — a basis whose α went to ∞ (q² ≤ s) is no longer an RV. Stored
   samples that are not RVs (including a just-deleted RV, which may "return to the buffer")
   are kept as buffer candidates while there is room (l); when the buffer is over-full, the
   candidate closest to the RVs, arg max_j max_r k(x_j, x_r), is dropped, repeatedly (as the
   text says; its equation, i_del = arg min_j k(x_j, X_RV), would drop the farthest). The
   dropped samples' rows and columns are removed from the kernel matrix. With l = 0 (oRVM)
   every non-RV is forgotten at once.

Memory is therefore O((#RV + l)²), never O(N²) in the number of samples seen.

Speed. A sample costs three compiled calls and a little Python: :func:`_open_fit` (step 1:
the new kernel column, computed compiled for an RBF kernel with the formula and order of
:meth:`RBFKernel.__call__`, the grown store and Φ, β and its limits with numpy's summation
order, and the sequential algorithm's setup), the α/β rounds of :mod:`sbrl.fa.sequential`
compiled for a single output, and :func:`_decremental_step` (step 3: the buffer selection
and the shrunk store). The compiled steps only copy, compare and repeat the numpy
expressions they replace in numpy's order, so the fit is the same to rounding: the same bits
where libm's exp (compiled) and numpy's agree, as on AVX2 machines; an ulp apart on some
kernel values where they do not, as on AVX-512 ones (tests/test_online_rvm.py and
tests/test_rvm.py state the bounds); ``bench/bench_rvm.py`` times a row. The
targets refresh reads k(x_j, x_r) off ``gram_`` instead of evaluating the kernel.

The posterior (μ, Σ) reported after a sample is the one fitted on the stored samples
*including* the new one, before the decremental step forgets samples: forgetting a sample
changes what is kept, not what was learned from it.

The noise precision β. The dissertation does not say how oRVM estimates β. Estimated from
the stored samples alone (the RVs and the new sample, each nearly explained by its own
basis) it is meaningless: on sorted sinc it swings between σ = 1e-7 and 0.6 and the oRVM
ends with 2 RVs. Here a
forgotten sample keeps informing β: its residual under the model that was fitted with it is
added to a running sum, and β maximises the stored samples' evidence times the likelihood
of those forgotten residuals, ½[n_f log β − β RSS_f] (:func:`sbrl.fa.sequential.update_beta`
with the state's ``extra_n``/``extra_rss``). So β estimates the noise from every sample seen, at O(1)
extra memory.

That is right for a fixed regression target, not for the TD targets of online RVM-RL
(Algorithm 1): there the targets of the stored samples are refreshed to the current Q before
each update, while a forgotten residual stays measured against the target of its time. When
the targets jump (the first visits to a goal raise Q by an order of magnitude) those stale
residuals dominate the sum for the rest of the run, β collapses (σ far above the Q
differences between actions), every basis is pruned and the agent stops learning. With
``beta_memory = m`` the pooled count and residual sum are discounted by λ = 1 − 1/m per
sample seen, n_f ← λ n_f + n_gone, RSS_f ← λ RSS_f + RSS_gone: the exponential forgetting of
recursive least squares, so β estimates the noise of about the last m samples. m = 0 keeps
the stored samples only, the literal reading of eq. 2.14 on oRVM's Φ. Online RVM-RL uses
m = 0 (:class:`sbrl.config.OnlineRVMRLConf`): with refreshed targets every stored target
but the new one is the model's own prediction, so β follows the current TD errors; in the
chain pilots (the fig-3.3 report notes) memories of 10, 100 and 1000 samples still lost the RVs,
m = 0 did not. On fixed regression targets (the sinc above) m = 0 is the poor choice.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Optional

import numpy as np
from numba import njit

from ..kernels import _COMPILED_MAX_ENTRIES, _COMPILED_MAX_FEATURES, RBFKernel, _rbf_exponent
from ._base import (BaseRVM, fast_cache, kernel_features, resolve_kernel, single_threaded_blas,
                    validated_once)
from ._validation import check_hyper, check_X, check_y
from .posterior import _beta_limits, _initial_beta
from .rvm import _DOC_STOP, DEFAULT_MAX_ITER, _warn_unconverged, doc_common, store_solution
from .sequential import DEFAULT_MAX_COSINE, SparseBayesState, _setup, maximise_evidence

__all__ = ["OnlineRVM"]

#: Why the online RVMs have no bias basis by default (their ``bias`` documentation).
ONLINE_BIAS_NOTE = """ Off by default online:
        section 3.1's Φ is the square kernel matrix of the stored samples, and a bias, which
        no stored sample carries, absorbs the few stored targets until every kernel basis is
        deleted and its sample forgotten (an oRVM on sorted sinc then keeps no RV)."""

#: Prior noise precision of a model that has seen no data (when ``beta_init`` is None).
EMPTY_BETA = 1.0
#: Empty arguments of :func:`_open_fit`: no standardisation, no kernel column given.
_NO_BOUNDS = np.zeros(0)
_NO_COLUMN = np.zeros(0)


class OnlineRVM(BaseRVM):
    __doc__ = (
        """Online (oRVM, ``buffer_size=0``) and buffered online (boRVM) RVM regression.

    ``partial_fit`` takes samples one at a time (a batch of n rows is streamed row by row)
    with the incremental / decremental kernel-matrix steps of section 3.1; see the module
    docstring. Before any data the model is the prior: ``predict`` returns mean 0 and std
    sqrt(1/β₀) (β₀ = ``beta_init`` or 1.0), which is what an RL agent needs for its first Q.

    Parameters
    ----------
    buffer_size : int, default=0
        l, the number of non-RV candidates kept (0 = oRVM; the dissertation uses 1–25)."""
        + doc_common(False, ONLINE_BIAS_NOTE)
        + _DOC_STOP.replace("Maximum number of iterations,", "Maximum number of iterations per sample,")
        + """    beta_init : float or None, default=None
        Noise precision before the first sample is fitted; None: 1 / (0.1·|t₀|)² from the
        first target. It is also the prior β of the empty model (1.0 if None).
    fit_beta : bool, default=True
        Re-estimate β after each sample from the stored samples and the forgotten samples'
        residuals (see the module doc); False keeps the starting β.
    beta_memory : float or None, default=None
        How long a forgotten sample's residual informs β, in samples seen: None, for ever
        (every sample seen counts equally); m > 0, exponentially forgotten with factor
        λ = 1 − 1/m per sample (an effective window of about m samples); 0, not at all (β
        from the stored samples only). A finite memory is for targets that change, such as
        the TD targets of online RVM-RL (see the module doc).

    Attributes
    ----------
    relevance_vectors_, coef_, alpha_, intercept_, intercept_alpha_, sigma_, beta_ :
        as :class:`sbrl.fa.RVM`.
    buffer_ : (b, d) the buffered candidate inputs (b ≤ buffer_size); ``buffer_targets_`` (b,)
    stored_X_, stored_t_ : the stored samples (RVs and buffer, in arrival order)
    stored_alpha_ : (n_stored,) α of each stored sample's basis (inf for buffer samples)
    gram_ : (n_stored, n_stored) the stored kernel matrix — the whole memory of the model
    n_samples_seen_ : samples streamed so far;  n_iter_, converged_ : of the last sample's fit
    n_unconverged_ : how many samples' fits ``max_iter`` stopped (the first one warns)
    forgotten_n_, forgotten_rss_ : (discounted) count and residual sum of squares of the
        forgotten samples
    """
    )

    _snapshot_attrs = BaseRVM._snapshot_attrs + (
        "stored_X_",
        "stored_t_",
        "stored_alpha_",
        "gram_",
        "n_samples_seen_",
        "n_unconverged_",
        "converged_",
        "forgotten_n_",
        "forgotten_rss_",
        "buffer_",
        "buffer_targets_",
    )

    def __init__(
        self,
        buffer_size: int = 0,
        kernel="rbf",
        gamma: float = 1.0,
        bounds=None,
        bias: bool = False,
        max_iter: int = DEFAULT_MAX_ITER,
        tol: float = 1e-5,
        beta_init: Optional[float] = None,
        fit_beta: bool = True,
        beta_memory: Optional[float] = None,
        beta_schedule: str = "converged",
        max_cosine: float = DEFAULT_MAX_COSINE,
    ):
        self.buffer_size = buffer_size
        self.kernel = kernel
        self.gamma = gamma
        self.bounds = bounds
        self.bias = bias
        self.max_iter = max_iter
        self.tol = tol
        self.beta_init = beta_init
        self.fit_beta = fit_beta
        self.beta_memory = beta_memory
        self.beta_schedule = beta_schedule
        self.max_cosine = max_cosine

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = False  # an empty model predicts the prior
        return tags

    # -- public API ------------------------------------------------------------------
    def fit(self, X: Any, y: Any) -> "OnlineRVM":
        """Forget everything, then stream the rows of (X, y) in order."""
        self._reset()
        return self.partial_fit(X, y)

    def partial_fit(self, X: Any, y: Any, refresh_targets: bool = False) -> "OnlineRVM":
        """Update with the rows of X (n, d) and targets y (n,), one sample at a time.

        ``refresh_targets=True`` first replaces the stored targets of the RVs and buffer
        samples by the model's current predictions at those inputs (Algorithm 1's
        "t_RV = Q(X_RV)": old TD targets go stale as Q improves); done before each row.
        """
        self._prepare()
        X = check_X(X, n_features=self.n_features_in_, estimator=self, copy=False)
        y = check_y(y, X.shape[0])
        with single_threaded_blas():
            for x_row, t_row in zip(X, y):
                if refresh_targets:
                    self._refresh_targets()
                self._close(self._solve(self._open(x_row, float(t_row))))
        return self

    def predict(self, X: Any, return_std: bool = False):
        """Predictive mean (eq. 2.15) and std (eq. 2.16); the prior (0, sqrt(1/β₀)) before
        any data."""
        if not hasattr(self, "beta_"):
            X = check_X(X, n_features=getattr(self, "n_features_in_", None) or self._kernel_dims(), estimator=self)
            return self._predict_checked(X, return_std)
        return super().predict(X, return_std=return_std)

    def _predict_checked(self, X: np.ndarray, return_std: bool = False, K: Any = None):
        if not hasattr(self, "beta_"):
            mean = np.zeros(X.shape[0])
            if not return_std:
                return mean
            return mean, np.full(X.shape[0], np.sqrt(1.0 / self._prior_beta()))
        return super()._predict_checked(X, return_std, K)

    def predict_gradient(self, X: Any) -> np.ndarray:
        if not hasattr(self, "beta_"):
            return np.zeros(check_X(X, n_features=getattr(self, "n_features_in_", None), estimator=self).shape)
        return super().predict_gradient(X)

    # -- internals -------------------------------------------------------------------
    def _kernel_dims(self) -> Optional[int]:
        try:
            return kernel_features(resolve_kernel(self))
        except ValueError:
            return None

    def _prior_beta(self) -> float:
        return float(self.beta_init) if self.beta_init is not None else EMPTY_BETA

    def _reset(self) -> None:
        for name in self._snapshot_attrs + ("kernel_", "relevance_indices_"):
            if name in self.__dict__:
                delattr(self, name)

    def _prepare(self) -> None:
        """Validate hyperparameters and create the empty memory on first use."""
        validated_once(self, self._check_hyper)
        if not hasattr(self, "stored_X_"):
            self.kernel_ = resolve_kernel(self)
            self.n_features_in_ = kernel_features(self.kernel_)
            self.n_samples_seen_ = 0
            self.n_unconverged_ = 0
            d = self.n_features_in_ or 0
            self.stored_X_ = np.zeros((0, d))
            self.stored_t_ = np.zeros(0)
            self.stored_alpha_ = np.zeros(0)
            self.gram_ = np.zeros((0, 0))
            self.intercept_alpha_ = np.inf
            self.forgotten_n_ = 0.0
            self.forgotten_rss_ = 0.0
        elif not hasattr(self, "kernel_"):
            self.kernel_ = resolve_kernel(self)

    def _check_hyper(self) -> None:
        check_hyper(self)
        l = self.buffer_size
        if isinstance(l, bool) or not isinstance(l, (int, np.integer)) or l < 0:
            raise ValueError(f"buffer_size must be an integer >= 0 (got {l!r})")
        forgetting_factor(self.beta_memory)  # validates

    def _refresh_targets(self) -> None:
        """stored_t_ ← the current predictive mean at the stored inputs. The kernel values
        k(x_j, x_r) between stored samples and RVs are the columns of ``gram_`` of the RVs
        (the RVs are stored samples; kernels are symmetric), so no kernel is evaluated: the
        result is ``predict``'s, to the rounding of two exps (the compiled step's libm exp and
        numpy's, equal on some CPUs, an ulp apart on others; tests/test_online_rvm.py)."""
        if hasattr(self, "beta_") and len(self.stored_X_):
            K = _rv_columns(self.gram_, self.stored_alpha_, bool(self.bias))  # C order, as the kernel's matrix
            if K.shape[1] != len(self.coef_) + bool(self.bias):  # pragma: no cover - a store not written here
                self.stored_t_ = self.predict(self.stored_X_)
                return
            self.stored_t_ = K @ self._weights()

    def _open(self, x: np.ndarray, t: float) -> SparseBayesState:
        """Incremental step: store (x, t), grow the kernel matrix; return the warm-started
        state of the sequential algorithm on the stored samples (candidates: every stored
        sample, then the bias, which the ``max_cosine`` test never blocks). One compiled call
        (:func:`_open_fit`); the new kernel column is computed there for an RBF kernel (the
        formula and order of :meth:`RBFKernel.__call__`), by the kernel otherwise."""
        if self.n_features_in_ is None:
            self.n_features_in_ = x.shape[0]
            self.stored_X_ = np.zeros((0, x.shape[0]))
        n = len(self.stored_t_)
        kern = self.kernel_
        rbf = type(kern) is RBFKernel and x.shape[0] < _COMPILED_MAX_FEATURES and n <= _COMPILED_MAX_ENTRIES
        if rbf:
            parts = kern.parts()
            offset, inv_sigma = (_NO_BOUNDS, _NO_BOUNDS) if parts.offset is None else (parts.offset, parts.scale)
            k_new, k_nn, gamma = _NO_COLUMN, 1.0, parts.gamma  # RBFKernel.diag is 1
        else:
            offset = inv_sigma = _NO_BOUNDS
            k_new = self.kernel_(self.stored_X_, x[None, :])[:, 0] if n else _NO_COLUMN
            k_nn, gamma = float(kern.diag(x[None, :])[0]), 0.0
        if hasattr(self, "beta_"):
            beta = float(self.beta_)
        else:  # NaN: the compiled step takes initial_beta of the stored targets
            beta = float(self.beta_init) if self.beta_init is not None else np.nan
        bias = bool(self.bias)
        Phi, X_new, Xn, t_all, a_all, lo, hi, Phin, scale, usable, exempt, setup = _open_fit(
            self.gram_, self.stored_X_, self.stored_t_, self.stored_alpha_, x, float(t), rbf, offset, inv_sigma,
            gamma, k_new, k_nn, bias, float(self.intercept_alpha_), beta)
        # the standardised inputs, for _close to hand predict its normalised RVs
        fast_cache(self)["opened"] = (X_new, parts, Xn) if rbf else None
        self.gram_ = Phi[:, : n + 1] if bias else Phi
        self.stored_X_ = X_new
        self.stored_t_ = t_all
        self.stored_alpha_ = a_all
        self.n_samples_seen_ += 1
        return SparseBayesState._from_setup(Phin, t_all, scale, usable, exempt, self.max_cosine, (lo, hi),
                                            self.forgotten_n_, self.forgotten_rss_, setup)

    def _solve(self, st: SparseBayesState) -> "SingleFit":
        """Run the sequential algorithm on one sample's state, warm-started."""
        n_iter, converged, _ = maximise_evidence([st], int(self.max_iter), float(self.tol), bool(self.fit_beta),
                                                 self.beta_schedule)
        return SingleFit.of(st, n_iter, converged)

    def _close(self, fit: "SingleFit") -> None:
        """Read the fitted model off the fit, then the decremental step."""
        n = len(self.stored_t_)
        act, alpha = fit.act, fit.alpha
        store_solution(self, self.stored_X_, act, alpha, fit.mu, fit.sigma, n)
        cache = fast_cache(self)
        opened = cache.pop("opened", None)
        if opened is not None and opened[0] is self.stored_X_:
            # the RVs' standardised inputs (BaseRVM._rv_normalised's cache): rows of the store's
            cache["rv"] = (self.relevance_vectors_, opened[1], opened[2][self.relevance_indices_])
        self.beta_ = fit.beta
        self.n_iter_ = fit.n_iter
        self.converged_ = fit.converged
        self.log_marginal_likelihood_ = fit.log_evidence
        if not fit.converged:
            # counted; warned about once per stream (not once per sample of an RL run)
            self.n_unconverged_ = getattr(self, "n_unconverged_", 0) + 1
            if self.n_unconverged_ == 1:
                _warn_unconverged(self, "per-sample fits that stop at max_iter are counted in n_unconverged_")
        self.scores_ = np.asarray([fit.log_evidence])
        # -- decremental step ------------------------------------------------------------
        # α of the stored samples (∞: not an RV), and which of them to keep
        keep, self.gram_, self.stored_X_, self.stored_t_, self.stored_alpha_, self.buffer_, self.buffer_targets_ = \
            _decremental_step(self.gram_, self.stored_X_, self.stored_t_, act, alpha, n, int(self.buffer_size))
        lam = forgetting_factor(self.beta_memory)
        if lam != 1.0:
            # older forgotten residuals count for less: one factor λ per sample seen
            self.forgotten_n_ *= lam
            self.forgotten_rss_ *= lam
        if lam and not keep.all():
            # the forgotten samples' residuals under the model just fitted keep informing β
            r = fit.residuals[~keep]
            self.forgotten_n_ += len(r)
            self.forgotten_rss_ += float(r @ r)
        # relevance_indices_ would index a store that keeps changing: not kept online
        self.__dict__.pop("relevance_indices_", None)

    def _set_batch_solution(self, X: np.ndarray, t: np.ndarray, st: SparseBayesState, n_iter: int,
                            converged: bool) -> None:
        """Become the model a batch fit on (X, t) found (used by MultiOutputRVM.fit): the RVs
        are stored with their targets, every other sample is forgotten (its residual kept for
        β unless ``beta_memory`` is 0), and the buffer starts empty."""
        self._reset()
        self._prepare()
        n = X.shape[0]
        act, alpha, mu, sigma = st.result()
        self.n_features_in_ = X.shape[1]
        store_solution(self, X, act, alpha, mu, sigma, n)
        self.__dict__.pop("relevance_indices_", None)
        self.beta_ = st.beta
        self.n_iter_ = n_iter
        self.converged_ = bool(converged)
        self.log_marginal_likelihood_ = st.L
        self.scores_ = np.asarray([st.L])
        kmask = act < n
        rv = act[kmask]
        self.stored_X_ = X[rv]
        self.stored_t_ = t[rv]
        self.stored_alpha_ = alpha[kmask]
        self.gram_ = self.kernel_(self.stored_X_, self.stored_X_) if len(rv) else np.zeros((0, 0))
        gone = np.ones(n, dtype=bool)
        gone[rv] = False
        if not forgetting_factor(self.beta_memory):
            gone[:] = False  # beta_memory = 0: β from the stored samples only
        r = t[gone] - self.predict(X[gone]) if gone.any() else np.zeros(0)
        self.forgotten_n_ = float(gone.sum())
        self.forgotten_rss_ = float(r @ r)
        self.n_samples_seen_ = n
        self.buffer_ = self.stored_X_[:0]
        self.buffer_targets_ = self.stored_t_[:0]

    def _select_buffer(self, rv: np.ndarray) -> np.ndarray:
        """Which stored samples to keep: all RVs, and at most ``buffer_size`` others. While
        too many candidates remain, drop the one closest to the RVs (largest kernel value to
        its nearest RV, section 3.1.1); with no RVs, drop the oldest."""
        return _buffer_keep(self.gram_, np.asarray(rv, dtype=bool), int(self.buffer_size))


# -- the compiled bookkeeping of the incremental and decremental steps -------------------
_jit = njit(cache=True, nogil=True)


@_jit
def _grow_store(gram, X, t, alpha, x, t_new, k_new, k_nn, bias, intercept_alpha):
    """The incremental step (section 3.1): the store (X, t, α) with the sample (x, t_new)
    appended (α = ∞: not yet an RV) and Φ = [G | 1], the kernel matrix G grown by the new
    sample's column k_new and k(x, x) = k_nn, then (``bias``) the bias column. Also the warm
    start: the in-model candidates (finite α, then the bias if its α is finite) and their α."""
    n, d = X.shape
    Phi = np.empty((n + 1, n + 1 + bias))
    for i in range(n):
        for j in range(n):
            Phi[i, j] = gram[i, j]
        Phi[i, n] = k_new[i]
        Phi[n, i] = k_new[i]
    Phi[n, n] = k_nn
    if bias:
        for i in range(n + 1):
            Phi[i, n + 1] = 1.0
    X_all = np.empty((n + 1, d))
    X_all[:n] = X
    X_all[n] = x
    t_all = np.empty(n + 1)
    t_all[:n] = t
    t_all[n] = t_new
    a_all = np.empty(n + 1)
    a_all[:n] = alpha
    a_all[n] = np.inf
    with_bias = bias and np.isfinite(intercept_alpha)
    m = 0
    for i in range(n + 1):
        if np.isfinite(a_all[i]):
            m += 1
    active = np.empty(m + with_bias, dtype=np.int64)
    active_alpha = np.empty(m + with_bias)
    m = 0
    for i in range(n + 1):
        if np.isfinite(a_all[i]):
            active[m] = i
            active_alpha[m] = a_all[i]
            m += 1
    if with_bias:
        active[m] = n + 1
        active_alpha[m] = intercept_alpha
    return Phi, X_all, t_all, a_all, active, active_alpha


@_jit
def _open_fit(gram, X, t, alpha, x, t_new, rbf, offset, inv_sigma, gamma, k_new, k_nn, bias, intercept_alpha,
              beta):
    """:meth:`OnlineRVM._open` compiled: the new sample's kernel column (``rbf``: exp(−γ‖x̃_j −
    x̃‖²) of the inputs standardised by ``offset`` and ``inv_sigma``, none if empty, as
    :meth:`RBFKernel.__call__` computes it; else ``k_new``), the grown store
    (:func:`_grow_store`), β (``beta``, or :func:`initial_beta` of the stored targets if NaN)
    clipped to :func:`beta_limits`, and the sequential algorithm's setup on a copy of Φ.
    Returns (Φ, X, X standardised (``rbf``; else no rows), t, α of the grown store, the β
    limits, the state's Φ, scale, usable and exempt, the setup's outputs)."""
    n, d = X.shape
    Xn = np.empty((n + 1 if rbf else 0, d))  # the grown store's inputs, standardised (row n: x)
    if rbf:
        for k in range(d):
            if offset.shape[0]:
                for j in range(n):
                    Xn[j, k] = (X[j, k] - offset[k]) * inv_sigma[k]
                Xn[n, k] = (x[k] - offset[k]) * inv_sigma[k]
            else:
                for j in range(n):
                    Xn[j, k] = X[j, k]
                Xn[n, k] = x[k]
        k_new = np.empty(n)
        for j in range(n):
            k_new[j] = np.exp(_rbf_exponent(Xn, j, Xn, n, d, gamma))
    Phi, X_all, t_all, a_all, active, active_alpha = _grow_store(gram, X, t, alpha, x, t_new, k_new, k_nn, bias,
                                                                 intercept_alpha)
    if np.isnan(beta):
        beta = _initial_beta(t_all)
    lo, hi = _beta_limits(t_all)
    beta = min(max(beta, lo), hi)
    Phin = Phi.copy()
    Mc = Phi.shape[1]
    scale = np.empty(Mc)
    usable = np.empty(Mc, dtype=np.bool_)
    exempt = np.zeros(Mc, dtype=np.bool_)
    exempt[n + 1:] = True  # the bias
    setup = _setup(Phin, t_all, True, scale, usable, active, active_alpha, True, beta)
    return Phi, X_all, Xn, t_all, a_all, lo, hi, Phin, scale, usable, exempt, setup


@_jit
def _rv_columns(gram, alpha, bias):
    """[G[:, RVs] | 1]: the stored samples' kernel values to the RVs (the stored samples of
    finite α, in order), then (``bias``) a column of ones."""
    n = alpha.shape[0]
    k = 0
    for j in range(n):
        if np.isfinite(alpha[j]):
            k += 1
    K = np.empty((n, k + bias))
    c = 0
    for j in range(n):
        if np.isfinite(alpha[j]):
            for i in range(n):
                K[i, c] = gram[i, j]
            c += 1
    if bias:
        for i in range(n):
            K[i, k] = 1.0
    return K


@_jit
def _buffer_keep(gram, rv, buffer_size):
    """Which stored samples to keep (see :meth:`OnlineRVM._select_buffer`): the candidates
    (non-RVs) in order of decreasing closeness max_r k(x_j, x_r) to the RVs, ties older
    first (a stable sort), lose the first ``excess``; with no RVs, the oldest go."""
    n = rv.shape[0]
    keep = np.ones(n, dtype=np.bool_)
    n_cand = 0
    for j in range(n):
        if not rv[j]:
            n_cand += 1
    excess = n_cand - buffer_size
    if excess <= 0:
        return keep
    cand = np.empty(n_cand, dtype=np.int64)
    c = 0
    for j in range(n):
        if not rv[j]:
            cand[c] = j
            c += 1
    if n_cand == n:  # no RVs
        for c in range(excess):
            keep[cand[c]] = False
        return keep
    neg_closeness = np.empty(n_cand)
    for c in range(n_cand):
        best = -np.inf
        for r in range(n):
            if rv[r] and gram[cand[c], r] > best:
                best = gram[cand[c], r]
        neg_closeness[c] = -best
    order = np.argsort(neg_closeness, kind="mergesort")  # stable
    for c in range(excess):
        keep[cand[order[c]]] = False
    return keep


@_jit
def _decremental_alpha_keep(gram, act, alpha, n, buffer_size):
    """After a sample's fit: each stored sample's α (∞ unless an in-model kernel basis, a
    candidate index < n; the bias is n) and which samples to keep (:func:`_buffer_keep`)."""
    new_alpha = np.full(n, np.inf)
    for i in range(act.shape[0]):
        if act[i] < n:
            new_alpha[act[i]] = alpha[i]
    rv = np.empty(n, dtype=np.bool_)
    for j in range(n):
        rv[j] = np.isfinite(new_alpha[j])
    return new_alpha, _buffer_keep(gram, rv, buffer_size)


@_jit
def _decremental_step(gram, X, t, act, alpha, n, buffer_size):
    """The decremental step after a sample's fit of the ``n`` stored samples (``act``,
    ``alpha``: the sorted in-model candidates and their α): which samples to keep
    (:func:`_decremental_alpha_keep`), the kept store (G, X, t, α; :func:`_forget`) and the
    buffer of the kept (:func:`_buffer_of`)."""
    new_alpha, keep = _decremental_alpha_keep(gram, act, alpha, n, buffer_size)
    G, X_kept, t_kept, a_kept = _forget(gram, X, t, new_alpha, keep)
    X_buf, t_buf = _buffer_of(X_kept, t_kept, a_kept)
    return keep, G, X_kept, t_kept, a_kept, X_buf, t_buf


@_jit
def _forget(gram, X, t, alpha, keep):
    """The decremental step's removal: the kept samples' rows and columns of G and their
    (x, t, α), in order."""
    m = 0
    for j in range(keep.shape[0]):
        if keep[j]:
            m += 1
    idx = np.empty(m, dtype=np.int64)
    m = 0
    for j in range(keep.shape[0]):
        if keep[j]:
            idx[m] = j
            m += 1
    G = np.empty((m, m))
    X_kept = np.empty((m, X.shape[1]))
    t_kept = np.empty(m)
    a_kept = np.empty(m)
    for i in range(m):
        for j in range(m):
            G[i, j] = gram[idx[i], idx[j]]
        X_kept[i] = X[idx[i]]
        t_kept[i] = t[idx[i]]
        a_kept[i] = alpha[idx[i]]
    return G, X_kept, t_kept, a_kept


@_jit
def _buffer_of(X, t, alpha):
    """The buffer: the stored samples that are not RVs (α = ∞), inputs and targets."""
    m = 0
    for j in range(alpha.shape[0]):
        if not np.isfinite(alpha[j]):
            m += 1
    X_buf = np.empty((m, X.shape[1]))
    t_buf = np.empty(m)
    m = 0
    for j in range(alpha.shape[0]):
        if not np.isfinite(alpha[j]):
            X_buf[m] = X[j]
            t_buf[m] = t[j]
            m += 1
    return X_buf, t_buf


def unconverged_fits(fa: Any) -> int:
    """How many per-sample fits of an online FA ``max_iter`` stopped before the stopping
    rule: an :class:`OnlineRVM`'s ``n_unconverged_``, summed over the outputs of a
    :class:`~sbrl.fa.multi.MultiOutputRVM` (0 for another FA, or before any sample)."""
    return sum(int(getattr(est, "n_unconverged_", 0)) for est in getattr(fa, "estimators_", [fa]))


def forgetting_factor(beta_memory: Optional[float]) -> float:
    """λ of ``beta_memory`` (see :class:`OnlineRVM`): 1 for None, 0 for 0, else 1 − 1/m."""
    if beta_memory is None:
        return 1.0
    try:
        m = float(beta_memory)
    except (TypeError, ValueError):
        m = float("nan")
    if isinstance(beta_memory, bool) or not (m == 0.0 or m >= 1.0) or not np.isfinite(m):
        raise ValueError(f"beta_memory must be None, 0 or a finite number >= 1 (got {beta_memory!r})")
    return 0.0 if m == 0.0 else 1.0 - 1.0 / m


class SingleFit(NamedTuple):
    """What one sample's fit leaves: the sorted in-model candidates with their α, μ, Σ in
    raw units, β, the final evidence, the residuals t − Φμ of every stored sample, the
    number of iterations and whether the stopping rule ended it."""

    act: np.ndarray
    alpha: np.ndarray
    mu: np.ndarray
    sigma: np.ndarray
    beta: float
    log_evidence: float
    residuals: np.ndarray
    n_iter: int
    converged: bool

    @classmethod
    def of(cls, st: SparseBayesState, n_iter: int, converged: bool) -> "SingleFit":
        act, alpha, mu, sigma = st.result()
        return cls(act, alpha, mu, sigma, st.beta, st.L, st.residuals(), int(n_iter), bool(converged))
