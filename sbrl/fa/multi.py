"""Multivariate (multi-output) RVM, moRVM (dissertation section 3.1.2).

Following Thayanathan et al., the dissertation builds a K-output RVM as K single-output
(bo)RVMs — each output has its own relevance vectors, α, μ and Σ — which may share one noise
precision,

    β_shared = K (N − Σγ) / Σ_k ‖t_k − Φ μ_k‖²,

the average-error form of eq. 2.14. We implement it as the maximum-evidence β of the K
models together, β = (Σ_k N_k − Σ_k Σ_i γ_ik) / Σ_k ‖t_k − Φ_k μ_k‖², which is the
dissertation's formula with Σγ read as the per-output average (and, online, lets the
outputs hold different numbers of stored samples N_k).

Three ways to train:

- ``fit(X, Y)``, Y (n, K): batch fast RVM per output, all samples candidates, β shared
  (``share_beta=True``) — then each output keeps only its RVs, ready for ``partial_fit``.
- ``partial_fit(X, Y)``: every output gets every sample, streamed as in
  :class:`sbrl.fa.OnlineRVM` (fig-3.1c), with β shared.
- ``partial_fit(X, y, output=k)``: only output k learns from the samples (moRVM-SARSA, where
  a sample is a target for the action taken only) and re-estimates its **own** β from its own
  data. Section 3.2 notes β_shared is a poor estimate under SARSA (the other outputs have no
  new target), so under these updates the outputs' β drift apart; a later all-output
  ``partial_fit`` starts the shared β from their geometric mean.
"""

from __future__ import annotations

import operator
from typing import Any, List, NamedTuple, Optional

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.exceptions import NotFittedError

from ..kernels import RBFKernel, make_kernel
from ._base import (SnapshotMixin, fast_cache, kernel_features, resolve_kernel, single_threaded_blas,
                    validated_once)
from ._validation import check_hyper, check_X, check_y, check_Y
from .online import OnlineRVM
from .online import ONLINE_BIAS_NOTE, SingleFit
from .posterior import beta_limits, clipped_initial_beta
from .rvm import _DOC_STOP, DEFAULT_MAX_ITER, _warn_unconverged, design_matrix, doc_common
from .sequential import DEFAULT_MAX_COSINE, SparseBayesState, maximise_evidence, normalise_columns

__all__ = ["MultiOutputRVM"]


class MultiOutputRVM(SnapshotMixin, RegressorMixin, BaseEstimator):
    __doc__ = (
        """Multi-output RVM (moRVM): one (bo)RVM per output, optionally sharing β.

    Parameters
    ----------
    n_outputs : int or None, default=None
        K. None: taken from the first Y given (needed before ``partial_fit(..., output=k)``
        or ``predict`` without data).
    buffer_size : int, default=0
        l of each output's buffered online RVM (section 3.1.1).
    share_beta : bool, default=True
        One β for all outputs in ``fit(X, Y)`` and ``partial_fit(X, Y)`` (β_shared).
        Updates of a single output (``output=k``) always re-estimate that output's own β."""
        + doc_common(False, ONLINE_BIAS_NOTE)
        + _DOC_STOP
        + """    beta_init, fit_beta, beta_memory : as :class:`sbrl.fa.OnlineRVM`.

    A 1-D y is one output: ``fit(X, y)`` then predicts 1-D means, as a single-output
    regressor does (scikit-learn's convention).

    Attributes
    ----------
    estimators_ : list of K :class:`sbrl.fa.OnlineRVM`, one per output
    relevance_vectors_ : list of K (k_k, d) arrays;  coef_ : list of K (k_k,) arrays
    n_relevance_vectors_ : Σ_k k_k, the total number of RVs (fig-3.1c, fig-3.4 count these)
    beta_ : (K,) each output's noise precision (all equal while β is shared)
    """
    )

    def __init__(
        self,
        n_outputs: Optional[int] = None,
        buffer_size: int = 0,
        share_beta: bool = True,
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
        self.n_outputs = n_outputs
        self.buffer_size = buffer_size
        self.share_beta = share_beta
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
        tags.target_tags.multi_output = True
        return tags

    # -- construction ------------------------------------------------------------------
    def _member_params(self) -> dict:
        p = self.get_params(deep=False)
        p.pop("n_outputs")
        p.pop("share_beta")
        return p

    def _prepare(self, n_outputs: Optional[int]) -> None:
        self._check_hyper()
        K = self.n_outputs
        if K is not None and (isinstance(K, bool) or not isinstance(K, (int, np.integer)) or K < 1):
            raise ValueError(f"n_outputs must be a positive integer or None (got {K!r})")
        if hasattr(self, "estimators_"):
            if n_outputs is not None and n_outputs != len(self.estimators_):
                raise ValueError(f"Y has {n_outputs} outputs but the model has {len(self.estimators_)}")
            return
        K = K if K is not None else n_outputs
        if K is None:
            raise ValueError("the number of outputs is unknown: set n_outputs or pass Y of shape (n, K)")
        if n_outputs is not None and n_outputs != K:
            raise ValueError(f"Y has {n_outputs} outputs but n_outputs={K}")
        self.estimators_: List[OnlineRVM] = [OnlineRVM(**self._member_params()) for _ in range(K)]
        self.n_outputs_ = K
        self.kernel_ = resolve_kernel(self)

    def _check_hyper(self) -> Any:
        """Validate the hyperparameters (the shared checks and the kernel's), once per set of
        values; returns the number of input features the kernel fixes (None if it does not)."""

        def check():
            check_hyper(self)
            return kernel_features(make_kernel(self.kernel, self.gamma, self.bounds))

        return validated_once(self, check)

    def _reset(self) -> None:
        for name in ("estimators_", "n_outputs_", "kernel_", "n_iter_", "converged_", "y_is_1d_"):
            self.__dict__.pop(name, None)

    # -- training ----------------------------------------------------------------------
    def fit(self, X: Any, Y: Any) -> "MultiOutputRVM":
        """Batch fit: for each output the fast RVM over all samples (every input a
        candidate), with one shared β if ``share_beta``. Y is (n, K), or (n,) for one output."""
        check_hyper(self)
        kern = resolve_kernel(self)
        X = check_X(X, n_features=kernel_features(kern), estimator=self)
        y_is_1d = np.asarray(Y).ndim == 1
        Y = check_Y(Y, X.shape[0], self.n_outputs)
        self._reset()
        self._prepare(Y.shape[1])
        N, K = Y.shape
        Phi, exempt = design_matrix(kern(X, X), self.bias)
        run = dict(max_iter=int(self.max_iter), tol=float(self.tol), fit_beta=bool(self.fit_beta),
                   beta_schedule=self.beta_schedule)
        with single_threaded_blas():
            Phin, scale, usable = normalise_columns(Phi, copy=False)
            betas = [clipped_initial_beta(self.beta_init, Y[:, k]) for k in range(K)]

            def state(k, beta, limits):
                return SparseBayesState(Phin, Y[:, k], beta, limits, exempt=exempt, max_cosine=self.max_cosine,
                                        normalised=(scale, usable))

            if self.share_beta:
                limits = beta_limits(Y.ravel())
                b0 = float(np.clip(np.exp(np.mean(np.log(betas))), *limits))
                states = [state(k, b0, limits) for k in range(K)]
                n_iter, converged, _ = maximise_evidence(states, **run)
                fits = [(n_iter, converged)] * K
            else:
                states, fits = [], []
                for k in range(K):
                    states.append(state(k, betas[k], beta_limits(Y[:, k])))
                    n_iter, converged, _ = maximise_evidence(states[-1:], **run)
                    fits.append((n_iter, converged))
            for k, (est, st) in enumerate(zip(self.estimators_, states)):
                est._set_batch_solution(X, Y[:, k], st, *fits[k])
        self.n_features_in_ = X.shape[1]
        self.n_iter_ = max(n for n, _ in fits)
        self.converged_ = all(c for _, c in fits)
        self.y_is_1d_ = bool(y_is_1d)
        if not self.converged_:
            _warn_unconverged(self)
        return self

    def partial_fit(self, X: Any, Y: Any, output: Optional[int] = None, refresh_targets: bool = False) -> "MultiOutputRVM":
        """Stream samples one at a time (see :class:`sbrl.fa.OnlineRVM`).

        ``output=None``: Y is (n, K) and every output learns every sample (β shared if
        ``share_beta``). ``output=k``: Y is y (n,), a target for output k only, which alone is
        updated, with its own β. ``refresh_targets`` replaces the stored targets of the
        updated outputs by their current predictions before each sample (Algorithm 1).
        """
        n_features = getattr(self, "n_features_in_", None) or self._check_hyper()
        X = check_X(X, n_features=n_features, estimator=self, copy=False)
        if output is None:
            Y = check_Y(Y, X.shape[0], getattr(self, "n_outputs_", None) or self.n_outputs)
            self._prepare(Y.shape[1])
            outputs = list(range(self.n_outputs_))
        else:
            self._prepare(None)
            if isinstance(output, bool) or not isinstance(output, (int, np.integer)) or not 0 <= output < self.n_outputs_:
                raise ValueError(f"output must be an integer in [0, {self.n_outputs_}) (got {output!r})")
            y = check_y(Y, X.shape[0])
            outputs = [int(output)]
        self.n_features_in_ = X.shape[1]
        shared = bool(self.share_beta) and len(outputs) > 1
        ests = [self.estimators_[k] for k in outputs]
        for est in ests:
            est._prepare()
        with single_threaded_blas():
            for i, x_row in enumerate(X):
                if refresh_targets:
                    for est in ests:
                        est._refresh_targets()
                targets = [float(y[i])] if output is not None else [float(Y[i, k]) for k in outputs]
                states = [est._open(x_row, t) for est, t in zip(ests, targets)]
                if shared:
                    n_iter, converged = self._shared_run(states)
                    for est, st in zip(ests, states):
                        est._close(SingleFit.of(st, n_iter, converged))
                else:
                    for est, st in zip(ests, states):
                        est._close(est._solve(st))
        self.n_iter_ = max(est.n_iter_ for est in ests)
        return self

    def _shared_run(self, states: List[SparseBayesState]):
        """One sample's fit of several outputs sharing β, started from the geometric mean of
        their β; returns (iterations, converged)."""
        betas = np.array([st.beta for st in states])
        limits = beta_limits(np.concatenate([st.t for st in states]))
        b = float(np.clip(np.exp(np.mean(np.log(betas))), *limits))
        for st in states:
            if st.beta != b:
                st.set_beta(b)
        n_iter, converged, _ = maximise_evidence(states, int(self.max_iter), float(self.tol), bool(self.fit_beta),
                                                 self.beta_schedule, beta_limits=limits)
        return n_iter, converged

    # -- prediction --------------------------------------------------------------------
    def _check_ready(self) -> None:
        if not hasattr(self, "estimators_"):
            if self.n_outputs is None:
                raise NotFittedError("This MultiOutputRVM has no data and no n_outputs; fit it or set n_outputs.")
            self._prepare(None)

    def predict(self, X: Any, return_std: bool = False):
        """Means (n, K) and, with ``return_std``, predictive stds (n, K) (eq. 3.1: output k
        uses its own μ_k, Σ_k and β_k); (n,) after ``fit`` on a 1-D y. Before any data: the
        prior (0, sqrt(1/β₀))."""
        out = self._predict_outputs(X, return_std)
        if not getattr(self, "y_is_1d_", False):
            return out
        return (out[0][:, 0], out[1][:, 0]) if return_std else out[:, 0]

    def _predict_outputs(self, X: Any, return_std: bool = False):
        self._check_ready()
        X = check_X(
            X, n_features=getattr(self, "n_features_in_", None) or kernel_features(self.kernel_), estimator=self, copy=False
        )
        n, K = X.shape[0], len(self.estimators_)
        mean = np.empty((n, K))
        std = np.empty((n, K)) if return_std else None
        plan = self._fast_plan()
        if plan is None or X.shape[1] != plan.d:
            for k, est in enumerate(self.estimators_):
                out = est._predict_checked(X, return_std)
                if return_std:
                    mean[:, k], std[:, k] = out
                else:
                    mean[:, k] = out
            return (mean, std) if return_std else mean
        # one kernel matrix to all outputs' relevance vectors, split into the outputs' blocks
        Kall = plan.kernel.normalised_matrix(plan.kernel.normalise(X), plan.R)
        for k, (est, block) in enumerate(zip(self.estimators_, plan.blocks)):
            if block is None:  # no relevance vectors (or no data): the output's own path
                out = est._predict_checked(X, return_std)
            else:
                a, b, w, bias = block
                Kb = Kall[:, a:b] if n == 1 else np.ascontiguousarray(Kall[:, a:b])
                if return_std:
                    out = est._predict_checked(X, True, Kb)
                else:
                    if bias:
                        Phi = np.empty((n, b - a + 1))
                        Phi[:, : b - a] = Kb
                        Phi[:, b - a] = 1.0
                        Kb = Phi
                    mean[:, k] = Kb @ w
                    continue
            if return_std:
                mean[:, k], std[:, k] = out
            else:
                mean[:, k] = out
        return (mean, std) if return_std else mean

    def _fast_plan(self) -> Optional["_PredictPlan"]:
        """How to evaluate all outputs' kernels at once (None: output by output). With the
        RBF kernel, which all outputs share, one kernel matrix to all outputs' relevance
        vectors is evaluated and split into blocks: its entries are computed independently,
        so each block is exactly the matrix the output would compute alone, and each mean is
        the same product as in the output's own ``predict``.

        Each output's part (its normalised relevance vectors and weights) is cached while the
        output's relevance vectors, weights, β, kernel and kernel parameters are the same
        objects; the plan, while every output's part is. An update of one output (moRVM-SARSA
        trains only the action taken) therefore rebuilds one part, then joins the parts."""
        cache = fast_cache(self)
        parts = cache.get("parts")
        if parts is None or len(parts) != len(self.estimators_):
            parts = cache["parts"] = [None] * len(self.estimators_)
            cache.pop("plan", None)
        changed = "plan" not in cache
        for k, est in enumerate(self.estimators_):
            d = est.__dict__
            kern = d.get("kernel_")
            sig = (est, d.get("beta_"), d.get("relevance_vectors_"), d.get("coef_"), d.get("intercept_"), kern,
                   kern.parts() if type(kern) is RBFKernel else None)
            part = parts[k]
            if part is None or not all(map(operator.is_, part[0], sig)):
                parts[k] = (sig, _output_part(est))
                changed = True
        if changed:
            cache["plan"] = self._make_plan([part for _, part in parts], cache)
        return cache["plan"]

    @staticmethod
    def _make_plan(parts: list, cache: dict) -> Optional["_PredictPlan"]:
        """Join the outputs' parts into one plan (None if an output cannot take part, fewer
        than two have relevance vectors, or their RBF parameters differ)."""
        if any(part is _NOT_RBF for part in parts):
            return None
        fast = [part for part in parts if part is not None]
        if len(fast) < 2:
            return None
        p0 = fast[0].parts
        if not all(_same_rbf(part.parts, p0, cache) for part in fast[1:]):
            return None
        blocks, start = [], 0
        for part in parts:
            if part is None:
                blocks.append(None)
                continue
            k = part.rvn.shape[0]
            blocks.append((start, start + k, part.weights, part.bias))
            start += k
        return _PredictPlan(fast[0].kernel, np.vstack([part.rvn for part in fast]), blocks, fast[0].rvn.shape[1])

    def predict_gradient(self, X: Any) -> np.ndarray:
        """∂f_k(x)/∂x for every row and output: shape (n, K, d)."""
        self._check_ready()
        return np.stack([est.predict_gradient(X) for est in self.estimators_], axis=1)

    @property
    def relevance_vectors_(self) -> List[np.ndarray]:
        d = getattr(self, "n_features_in_", None) or 0
        return [
            est.relevance_vectors_ if hasattr(est, "beta_") else np.zeros((0, d)) for est in self._members()
        ]

    @property
    def coef_(self) -> List[np.ndarray]:
        return [est.coef_ if hasattr(est, "beta_") else np.zeros(0) for est in self._members()]

    @property
    def alpha_(self) -> List[np.ndarray]:
        return [est.alpha_ if hasattr(est, "beta_") else np.zeros(0) for est in self._members()]

    @property
    def sigma_(self) -> List[np.ndarray]:
        return [est.sigma_ if hasattr(est, "beta_") else np.zeros((int(self.bias),) * 2) for est in self._members()]

    @property
    def intercept_(self) -> np.ndarray:
        return np.array([est.intercept_ if hasattr(est, "beta_") else 0.0 for est in self._members()])

    @property
    def beta_(self) -> np.ndarray:
        return np.array([est.beta_ if hasattr(est, "beta_") else est._prior_beta() for est in self._members()])

    @property
    def n_relevance_vectors_(self) -> int:
        return int(sum(len(rv) for rv in self.relevance_vectors_))

    def _members(self) -> List[OnlineRVM]:
        if not hasattr(self, "estimators_"):
            raise NotFittedError("This MultiOutputRVM instance is not fitted yet.")
        return self.estimators_

    # -- snapshots ---------------------------------------------------------------------
    def _snapshot_arrays(self) -> dict:
        out = {}
        if hasattr(self, "estimators_"):
            out["n_outputs_"] = np.asarray(self.n_outputs_)
            if hasattr(self, "y_is_1d_"):
                out["y_is_1d_"] = np.asarray(self.y_is_1d_)
            if hasattr(self, "n_features_in_"):
                out["n_features_in_"] = np.asarray(self.n_features_in_)
            for k, est in enumerate(self.estimators_):
                for name, a in est._snapshot_arrays().items():
                    out[f"out{k}.{name}"] = a
        return out

    def _restore_arrays(self, arrays: dict) -> None:
        if "n_outputs_" not in arrays:
            return
        K = int(arrays["n_outputs_"])
        if "y_is_1d_" in arrays:
            self.y_is_1d_ = bool(arrays["y_is_1d_"])
        self.estimators_ = [OnlineRVM(**self._member_params()) for _ in range(K)]
        self.n_outputs_ = K
        if "n_features_in_" in arrays:
            self.n_features_in_ = int(arrays["n_features_in_"])
        for k, est in enumerate(self.estimators_):
            prefix = f"out{k}."
            est._restore_arrays({n[len(prefix):]: a for n, a in arrays.items() if n.startswith(prefix)})
            est._after_load()

    def _after_load(self) -> None:
        if hasattr(self, "estimators_"):
            self.kernel_ = resolve_kernel(self)


class _OutputPart(NamedTuple):
    """One output's share of the prediction plan."""

    kernel: Any  # the output's RBFKernel
    parts: Any  # its RBFParts (γ and the normalisation)
    rvn: np.ndarray  # its relevance vectors, normalised
    weights: np.ndarray  # its weights (and bias weight)
    bias: bool


#: An output whose kernel values cannot come from the shared matrix (not an RBFKernel).
_NOT_RBF = object()


def _output_part(est: OnlineRVM):
    """The output's :class:`_OutputPart`; None without relevance vectors (or data): it
    predicts on its own path; ``_NOT_RBF`` if its kernel cannot be shared."""
    if not hasattr(est, "beta_") or not len(est.relevance_vectors_):
        return None
    rvn = est._rv_normalised(est.relevance_vectors_)
    if rvn is None:
        return _NOT_RBF
    return _OutputPart(est.kernel_, est.kernel_.parts(), rvn, est._weights(), bool(est.bias))


def _same_rbf(p, p0, cache: dict) -> bool:
    """Whether two RBFParts give the same kernel (γ and normalisation); remembered per pair
    of parts objects (which are fixed while their kernels' parameters are unchanged)."""
    if p is p0:
        return True
    seen = cache.setdefault("same_rbf", {})
    entry = seen.get((id(p), id(p0)))
    if entry is None or entry[0] is not p or entry[1] is not p0:
        same = (
            p.gamma == p0.gamma
            and (p.offset is None) == (p0.offset is None)
            and (p0.offset is None or (np.array_equal(p.offset, p0.offset) and np.array_equal(p.scale, p0.scale)))
        )
        if len(seen) > 64:  # parts replaced many times (parameters reassigned): start afresh
            seen.clear()
        entry = seen[(id(p), id(p0))] = (p, p0, same)  # holding p, p0 keeps their ids unique
    return entry[2]


class _PredictPlan(NamedTuple):
    kernel: Any  # the RBFKernel all outputs share (the first output's; equal parameters)
    R: np.ndarray  # all outputs' normalised relevance vectors, stacked
    blocks: list  # per output: (first column, last column + 1, weights, bias) or None
    d: int  # input dimension
