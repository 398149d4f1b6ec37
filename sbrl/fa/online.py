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
   candidate closest to the RVs, arg max_j max_r k(x_j, x_r), is dropped, repeatedly. The
   dropped samples' rows and columns are removed from the kernel matrix. With l = 0 (oRVM)
   every non-RV is forgotten at once.

Memory is therefore O((#RV + l)²), never O(N²) in the number of samples seen.

The posterior (μ, Σ) reported after a sample is the one fitted on the stored samples
*including* the new one, before the decremental step forgets samples: forgetting a sample
changes what is kept, not what was learned from it.

The noise precision β. The dissertation does not say how oRVM estimates β. Estimated from
the stored samples alone (the RVs and the new sample, each nearly explained by its own
basis) it is meaningless: on sorted sinc it swings between σ = 1e-7 and 0.6 and the oRVM
ends with 2 RVs. Here a
forgotten sample keeps informing β: its residual under the model that was fitted with it is
added to a running sum, and β maximises the stored samples' evidence times the likelihood
of those forgotten residuals, ½[n_f log β − β RSS_f] (:func:`sbrl.fa.rvm.pooled_beta_update`
with ``extra_n``/``extra_rss``). So β estimates the noise from every sample seen, at O(1)
extra memory.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from ._base import BaseRVM, kernel_features, resolve_kernel, single_threaded_blas
from ._validation import check_hyper, check_X, check_y
from .rvm import _DOC_COMMON, _DOC_SEQUENTIAL_STOP, SequentialSparseBayes, _store_solution, beta_limits, initial_beta, maximise_evidence

__all__ = ["OnlineRVM"]

#: Prior noise precision of a model that has seen no data (when ``beta_init`` is None).
EMPTY_BETA = 1.0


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
        + _DOC_COMMON
        + _DOC_SEQUENTIAL_STOP.replace("Maximum number of iterations,", "Maximum number of iterations per sample,")
        + """    beta_init : float or None, default=None
        Noise precision before the first sample is fitted; None: 1 / (0.1·|t₀|)² from the
        first target. It is also the prior β of the empty model (1.0 if None).
    fit_beta : bool, default=True
        Re-estimate β after each sample from *every* sample seen (see the module doc);
        False keeps the starting β.

    Attributes
    ----------
    relevance_vectors_, coef_, alpha_, intercept_, intercept_alpha_, sigma_, beta_ :
        as :class:`sbrl.fa.RVM`.
    buffer_ : (b, d) the buffered candidate inputs (b ≤ buffer_size); ``buffer_targets_`` (b,)
    stored_X_, stored_t_ : the stored samples (RVs and buffer, in arrival order)
    stored_alpha_ : (n_stored,) α of each stored sample's basis (inf for buffer samples)
    gram_ : (n_stored, n_stored) the stored kernel matrix — the whole memory of the model
    n_samples_seen_ : samples streamed so far;  n_iter_ : iterations at the last sample
    forgotten_n_, forgotten_rss_ : count and residual sum of squares of forgotten samples
    """
    )

    _snapshot_attrs = BaseRVM._snapshot_attrs + (
        "stored_X_",
        "stored_t_",
        "stored_alpha_",
        "gram_",
        "n_samples_seen_",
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
        max_iter: int = 100,
        tol: float = 1e-5,
        beta_init: Optional[float] = None,
        fit_beta: bool = True,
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
        X = check_X(X, n_features=self.n_features_in_, estimator=self)
        y = check_y(y, X.shape[0])
        with single_threaded_blas():
            for x_row, t_row in zip(X, y):
                if refresh_targets:
                    self._refresh_targets()
                st = self._open(x_row, float(t_row))
                n_iter, _, _ = maximise_evidence(
                    [st], int(self.max_iter), float(self.tol), fit_beta=bool(self.fit_beta), record=False, beta_schedule=False
                )
                self._close(st, n_iter)
        return self

    def predict(self, X: Any, return_std: bool = False):
        """Predictive mean (eq. 2.15) and std (eq. 2.16); the prior (0, sqrt(1/β₀)) before
        any data."""
        if not hasattr(self, "beta_"):
            X = check_X(X, n_features=getattr(self, "n_features_in_", None) or self._kernel_dims(), estimator=self)
            mean = np.zeros(X.shape[0])
            if not return_std:
                return mean
            return mean, np.full(X.shape[0], np.sqrt(1.0 / self._prior_beta()))
        return super().predict(X, return_std=return_std)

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
        check_hyper(self)
        l = self.buffer_size
        if isinstance(l, bool) or not isinstance(l, (int, np.integer)) or l < 0:
            raise ValueError(f"buffer_size must be an integer >= 0 (got {l!r})")
        if not hasattr(self, "stored_X_"):
            self.kernel_ = resolve_kernel(self)
            self.n_features_in_ = kernel_features(self.kernel_)
            self.n_samples_seen_ = 0
            d = self.n_features_in_ or 0
            self.stored_X_ = np.zeros((0, d))
            self.stored_t_ = np.zeros(0)
            self.stored_alpha_ = np.zeros(0)
            self.gram_ = np.zeros((0, 0))
            self.intercept_alpha_ = np.inf
            self.forgotten_n_ = 0
            self.forgotten_rss_ = 0.0
        elif not hasattr(self, "kernel_"):
            self.kernel_ = resolve_kernel(self)

    def _refresh_targets(self) -> None:
        if hasattr(self, "beta_") and len(self.stored_X_):
            self.stored_t_ = self.predict(self.stored_X_)

    def _open(self, x: np.ndarray, t: float) -> SequentialSparseBayes:
        """Incremental step: store (x, t), grow the kernel matrix, build the warm-started
        sequential state on the stored samples."""
        if self.n_features_in_ is None:
            self.n_features_in_ = x.shape[0]
            self.stored_X_ = np.zeros((0, x.shape[0]))
        n = len(self.stored_t_)
        k_new = self.kernel_(self.stored_X_, x[None, :])[:, 0] if n else np.zeros(0)
        k_nn = float(self.kernel_.diag(x[None, :])[0])
        G = np.empty((n + 1, n + 1))
        G[:n, :n] = self.gram_
        G[:n, n] = G[n, :n] = k_new
        G[n, n] = k_nn
        self.gram_ = G
        self.stored_X_ = np.vstack([self.stored_X_, x[None, :]])
        self.stored_t_ = np.append(self.stored_t_, t)
        self.stored_alpha_ = np.append(self.stored_alpha_, np.inf)
        self.n_samples_seen_ += 1
        Phi = G
        if self.bias:
            Phi = np.hstack([G, np.ones((n + 1, 1))])
        active = list(np.flatnonzero(np.isfinite(self.stored_alpha_)))
        alpha = list(self.stored_alpha_[active])
        if self.bias and np.isfinite(self.intercept_alpha_):
            active.append(n + 1)
            alpha.append(self.intercept_alpha_)
        t_all = self.stored_t_
        if hasattr(self, "beta_"):
            beta = self.beta_
        elif self.beta_init is not None:
            beta = float(self.beta_init)
        else:
            beta = initial_beta(t_all)
        lo, hi = beta_limits(t_all)
        beta = float(np.clip(beta, lo, hi))
        st = SequentialSparseBayes(Phi, t_all, beta, active=active, alpha=np.asarray(alpha), beta_limits=(lo, hi))
        st.extra_n, st.extra_rss = float(self.forgotten_n_), float(self.forgotten_rss_)
        return st

    def _close(self, st: SequentialSparseBayes, n_iter: int) -> None:
        """Read the fitted model off the state, then the decremental step."""
        n = len(self.stored_t_)
        act, alpha, mu, sigma, post = st.result()
        residuals = st.residuals()
        _store_solution(self, self.stored_X_, act, alpha, mu, sigma, n)
        self.beta_ = st.beta
        self.n_iter_ = n_iter
        self.log_marginal_likelihood_ = post.log_evidence
        self.scores_ = np.asarray([post.log_evidence])
        new_alpha = np.full(n, np.inf)
        kmask = act < n
        new_alpha[act[kmask]] = alpha[kmask]
        self.stored_alpha_ = new_alpha
        # -- decremental step ------------------------------------------------------------
        keep = self._select_buffer(np.isfinite(new_alpha))
        if not np.all(keep):
            # the forgotten samples' residuals under the model just fitted keep informing β
            gone = ~keep
            r = residuals[gone]
            self.forgotten_n_ += int(gone.sum())
            self.forgotten_rss_ += float(r @ r)
            idx = np.flatnonzero(keep)
            self.gram_ = self.gram_[np.ix_(idx, idx)]
            self.stored_X_ = self.stored_X_[idx]
            self.stored_t_ = self.stored_t_[idx]
            self.stored_alpha_ = self.stored_alpha_[idx]
        rv = np.isfinite(self.stored_alpha_)
        # relevance_indices_ would index a store that keeps changing: not kept online
        self.__dict__.pop("relevance_indices_", None)
        self.buffer_ = self.stored_X_[~rv]
        self.buffer_targets_ = self.stored_t_[~rv]

    def _set_batch_solution(self, X: np.ndarray, t: np.ndarray, st: SequentialSparseBayes, n_iter: int) -> None:
        """Become the model a batch fit on (X, t) found (used by MultiOutputRVM.fit): the RVs
        are stored with their targets, every other sample is forgotten (its residual kept for
        β), and the buffer starts empty."""
        self._reset()
        self._prepare()
        n = X.shape[0]
        act, alpha, mu, sigma, post = st.result()
        self.n_features_in_ = X.shape[1]
        _store_solution(self, X, act, alpha, mu, sigma, n)
        self.__dict__.pop("relevance_indices_", None)
        self.beta_ = st.beta
        self.n_iter_ = n_iter
        self.log_marginal_likelihood_ = post.log_evidence
        self.scores_ = np.asarray([post.log_evidence])
        kmask = act < n
        rv = act[kmask]
        self.stored_X_ = X[rv]
        self.stored_t_ = t[rv]
        self.stored_alpha_ = alpha[kmask]
        self.gram_ = self.kernel_(self.stored_X_, self.stored_X_) if len(rv) else np.zeros((0, 0))
        gone = np.ones(n, dtype=bool)
        gone[rv] = False
        r = t[gone] - self.predict(X[gone]) if gone.any() else np.zeros(0)
        self.forgotten_n_ = int(gone.sum())
        self.forgotten_rss_ = float(r @ r)
        self.n_samples_seen_ = n
        self.buffer_ = self.stored_X_[:0]
        self.buffer_targets_ = self.stored_t_[:0]

    def _select_buffer(self, rv: np.ndarray) -> np.ndarray:
        """Which stored samples to keep: all RVs, and at most ``buffer_size`` others. While
        too many candidates remain, drop the one closest to the RVs (largest kernel value to
        its nearest RV, section 3.1.1); with no RVs, drop the oldest."""
        keep = np.ones(len(rv), dtype=bool)
        cand = list(np.flatnonzero(~rv))
        excess = len(cand) - int(self.buffer_size)
        if excess <= 0:
            return keep
        if np.any(rv):
            closeness = self.gram_[np.ix_(cand, np.flatnonzero(rv))].max(axis=1)
            # dropping one candidate does not change the others' closeness to the RVs, so
            # "repeatedly drop the closest" = drop the `excess` closest (stable: older first)
            order = np.argsort(-closeness, kind="stable")[:excess]
        else:
            order = np.arange(excess)
        keep[np.asarray(cand)[order]] = False
        return keep
