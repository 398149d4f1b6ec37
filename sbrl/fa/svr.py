"""Accurate online support vector regression (AOSVR).

J. Ma, J. Theiler, S. Perkins, "Accurate on-line support vector regression", Neural
Computation 15(11):2683-2703, 2003 (ref. [75] of the dissertation), the function
approximator of the SVR-RL agents of Lee et al. 2009/2010 (refs. [61], [62]); the
dissertation uses it for Table 4.1 (growth of the number of support vectors).

Problem (ε-insensitive SVR, dissertation Sec. 2.3.2).  With θ_i = α_i − α_i*,
Q_ij = k(x_i, x_j), f(x) = Σ_i θ_i k(x_i, x) + b and the margin function
h(x_i) = f(x_i) − y_i, the dual is

    min_θ ½ θᵀQθ + ε Σ|θ_i| − yᵀθ    s.t.  Σθ_i = 0,  −C ≤ θ_i ≤ C.

Its KKT conditions split the samples into three sets (Ma et al., Sec. 2):

    E  (error SVs):   |θ_i| = C,        θ_i = −C ⇒ h_i ≥ ε,  θ_i = C ⇒ h_i ≤ −ε
    S  (margin SVs):  0 < |θ_i| < C,    θ_i < 0 ⇒ h_i = ε,   θ_i > 0 ⇒ h_i = −ε
    R  (remaining):   θ_i = 0,          |h_i| ≤ ε

Incremental step (a new sample c, θ_c = 0).  If |h_c| ≤ ε it joins R.  Otherwise θ_c is
moved towards −sign(h_c)·C while every other sample keeps its KKT condition: the margin
SVs stay on the tube's edge and Σθ stays 0, which fixes the changes (Ma et al., Sec. 3)

    [Δb; Δθ_S] = β Δθ_c,        β = −R [1; Q_Sc],   R = [[0, 1ᵀ], [1, Q_SS]]⁻¹
    Δh_n = γ_n Δθ_c,            γ_n = Q_nc + Σ_{j∈S} Q_nj β_j + β_b   (γ_n = 0 on S)

The step is the largest one that keeps all sets valid ("bookkeeping", Ma et al.):
c reaches the tube edge (joins S) or θ_c reaches ±C (joins E) -- then c is done; or a
margin SV's θ reaches 0 (→ R) or ±C (→ E); or an error SV's or remaining sample's h reaches
the edge (→ S).  The sets and R are updated and the step repeats.  R is grown and shrunk
by the rank-one formulas of Ma et al.::

    add k:    R ← [[R, 0], [0, 0]] + (1/κ_k) [β; 1][β; 1]ᵀ,  β = −R[1; Q_Sk],
              κ_k = Q_kk + [1; Q_Sk]ᵀ β
    remove k: R_II ← R_II − R_Ik R_kI / R_kk

When S is empty, θ_c cannot move alone (Σθ = 0), so only b moves (γ_n = 1) until a
sample joins S (or c reaches the tube).

Decremental step (forget sample c, Ma et al.): if c ∈ R drop it; otherwise take it
out of S, drive θ_c to 0 with the same bookkeeping, then drop it.

The solution (f, and the sets up to degenerate ties) is that of the batch problem, e.g.
scikit-learn's ``SVR`` with the same C, ε and kernel.

Speed. Each bookkeeping step's search for the next event — a pass over all n samples —
runs compiled (:func:`_next_event`, numba, no fast-math); the products with R and with the
cached kernel rows Q_S stay numpy's, so the results are those of the vectorised search bit
for bit. A removed sample's row and column are dropped by shifting the later ones up.
"""

from __future__ import annotations

import json

import numpy as np
from numba import njit
from sklearn.base import BaseEstimator, RegressorMixin

from sbrl.kernels import RBFKernel

from sbrl.fa.gptd import _params_from_json, _params_json

__all__ = ["OnlineSVR"]

_R, _S, _E, _OUT = 0, 1, 2, -1  # set labels (_OUT: the sample being added or forgotten)
_TINY = 1e-12
_REFRESH_EVERY = 50  # recompute the margins h exactly every this many added samples
_NO_RATE = np.zeros(0)

# The events that end a bookkeeping step (Ma et al.):
C_DONE = 0  # unlearn: θ_c reaches 0
C_S = 1  # learn: h_c reaches the tube edge, c joins S
C_E = 2  # learn: θ_c reaches ±C, c joins E
C_R = 3  # learn with S empty: b moves c into the tube, c joins R
S_E = 4  # a margin SV's θ reaches ±C (→ E)
S_R = 5  # a margin SV's θ reaches 0 (→ R)
TO_UPPER = 6  # an error SV's or remaining sample's h reaches +ε (→ S)
TO_LOWER = 7  # ... reaches −ε (→ S)


@njit(inline="always")
def _argmin(values, m):
    """np.argmin of values[:m]: the first smallest entry (the first NaN if there is one)."""
    w = 0
    best = values[0]
    if best != best:
        return 0
    for i in range(1, m):
        v = values[i]
        if v != v:
            return i
        if v < best:
            best, w = v, i
    return w


@njit(cache=True, error_model="numpy")
def _next_event(c, unlearn, q, target_c, C, eps, theta, h, dh, sets, side, S, rate, n):
    """The bookkeeping step's length L and the event that ends it (Ma et al.): the smallest
    step at which the moving sample c, a margin SV (θ_j reaches 0 or ±C at the rate
    ``rate`` = dθ_S/dL) or an error SV / remaining sample (h_n reaches the tube edge at the
    rate ``dh`` = dh/dL) changes set. Returns (L, event, sample), or event −1 if no step is
    admissible. The events are offered in a fixed order — the moving sample's, the margin
    SVs' (θ rising, then falling), then the four groups of error SVs and remaining samples
    — and a tie goes to the first offered, within a group to the lowest index, as
    ``np.argmin`` does (the scalar operations of the step lengths are those of the
    vectorised formulas they replace, bit for bit: tests/test_svr.py)."""
    cand_L = np.empty(9)
    cand_kind = np.empty(9, dtype=np.int64)
    cand_idx = np.empty(9, dtype=np.int64)
    m = 0
    has_S = S.shape[0] > 0

    # --- the moving sample itself (a negative length is clipped to 0: max(L, 0))
    if unlearn:
        if has_S:
            cand_L[m], cand_kind[m], cand_idx[m] = abs(theta[c]), C_DONE, c
            m += 1
    elif has_S:
        if dh[c] * (target_c - h[c]) > 0:
            L = (target_c - h[c]) / dh[c]
            cand_L[m], cand_kind[m], cand_idx[m] = 0.0 if 0.0 > L else L, C_S, c
            m += 1
        L = C - q * theta[c]
        cand_L[m], cand_kind[m], cand_idx[m] = 0.0 if 0.0 > L else L, C_E, c
        m += 1
    else:
        L = (target_c - h[c]) / dh[c]
        cand_L[m], cand_kind[m], cand_idx[m] = 0.0 if 0.0 > L else L, C_R, c
        m += 1

    # --- margin SVs: θ_j reaches 0 (→ R) or ±C (→ E); plus side θ ∈ [0, C], else [−C, 0]
    ns = S.shape[0]
    if ns:
        L_up = np.empty(ns)
        L_dn = np.empty(ns)
        for j in range(ns):
            plus = side[S[j]] > 0
            L_up[j] = ((C if plus else 0.0) - theta[S[j]]) / rate[j] if rate[j] > _TINY else np.inf
            L_dn[j] = ((0.0 if plus else -C) - theta[S[j]]) / rate[j] if rate[j] < -_TINY else np.inf
        for up in (True, False):
            L_all = L_up if up else L_dn
            j = _argmin(L_all, ns)
            if np.isfinite(L_all[j]):
                L = L_all[j]
                to_E = (side[S[j]] > 0) == up  # rising on the plus side, falling on the minus
                cand_L[m], cand_kind[m], cand_idx[m] = 0.0 if 0.0 > L else L, S_E if to_E else S_R, S[j]
                m += 1

    # --- error SVs and remaining samples: h reaches the tube edge (→ S), in four groups:
    # E with θ > 0 and h rising (→ −ε), E with θ < 0 falling (→ +ε), R rising (→ +ε),
    # R falling (→ −ε)
    for group in range(4):
        best, w = 0.0, -1
        for i in range(n):
            if i == c:
                continue
            if group == 0:
                ok = sets[i] == _E and theta[i] > 0 and dh[i] > _TINY
            elif group == 1:
                ok = sets[i] == _E and theta[i] < 0 and dh[i] < -_TINY
            elif group == 2:
                ok = sets[i] == _R and dh[i] > _TINY
            else:
                ok = sets[i] == _R and dh[i] < -_TINY
            if not ok:
                continue
            edge = eps if group == 1 or group == 2 else -eps
            L = (edge - h[i]) / dh[i]
            if w < 0 or (best == best and (L != L or L < best)):  # np.argmin: first min / NaN
                best, w = L, i
        if w >= 0:
            cand_L[m], cand_kind[m], cand_idx[m] = 0.0 if 0.0 > best else best, \
                TO_LOWER if group == 0 or group == 3 else TO_UPPER, w
            m += 1

    if m == 0:
        return np.nan, -1, -1
    w = _argmin(cand_L, m)
    return cand_L[w], cand_kind[w], cand_idx[w]


class OnlineSVR(RegressorMixin, BaseEstimator):
    """ε-SVR trained one sample at a time, exactly (Ma, Theiler & Perkins 2003).

    Parameters
    ----------
    C : float
        Box constraint C > 0.
    epsilon : float
        Width ε ≥ 0 of the insensitive tube.
    gamma : float
        RBF kernel k(x, y) = exp(−γ‖x̃ − ỹ‖²) (ignored when ``kernel`` is given).
    bounds : (array_like, array_like) or None
        ``(lower, upper)``; the RBF works on x̃ = (x − centre)·√12/(upper − lower), the
        inputs standardised by the uniform moments of the bounds (the normalisation of
        ``sbrl.kernels``).
    kernel : callable or None
        ``kernel(X, Y) -> matrix`` on raw inputs, replacing the RBF.
    max_steps : int
        Safety limit on bookkeeping steps per added/removed sample.

    Attributes
    ----------
    X_, y_ : ndarray
        Training inputs and targets (row i = sample i; :meth:`forget` removes rows).
    coef_ : ndarray (n,)
        θ_i = α_i − α_i* of every training sample.
    intercept_ : float
        b.
    support_ : ndarray of int
        Indices of the support vectors (θ ≠ 0: S ∪ E, bar a margin SV sitting exactly at
        θ = 0 in a degenerate tie).
    support_vectors_ : ndarray
    dual_coef_ : ndarray
        θ of the support vectors.
    n_support_ : int
    margin_support_, error_support_, remaining_ : ndarray of int
        Indices of S, E and R.
    """

    def __init__(self, C=1.0, epsilon=0.1, gamma=1.0, bounds=None, kernel=None,
                 max_steps=100000):
        self.C = C
        self.epsilon = epsilon
        self.gamma = gamma
        self.bounds = bounds
        self.kernel = kernel
        self.max_steps = max_steps

    # ------------------------------------------------------------------ set-up
    def _validate(self):
        if not (np.isscalar(self.C) and self.C > 0):
            raise ValueError(f"C must be > 0, got {self.C!r}")
        if not (np.isscalar(self.epsilon) and self.epsilon >= 0):
            raise ValueError(f"epsilon must be >= 0, got {self.epsilon!r}")
        if self.kernel is None and not (np.isscalar(self.gamma) and self.gamma > 0):
            raise ValueError(f"gamma must be > 0, got {self.gamma!r}")
        if self.kernel is not None and not callable(self.kernel):
            raise ValueError("kernel must be callable kernel(X, Y) -> matrix or None")
        if self.bounds is not None:
            lo, hi = (np.asarray(b, dtype=float) for b in self.bounds)
            if np.any(~np.isfinite(hi - lo)) or np.any(hi <= lo):
                raise ValueError("bounds must be finite with upper > lower for every input")
        if int(self.max_steps) != self.max_steps or self.max_steps < 1:
            raise ValueError(f"max_steps must be a positive integer, got {self.max_steps!r}")

    def _k(self, X, Y):
        X = np.atleast_2d(np.asarray(X, dtype=float))
        Y = np.atleast_2d(np.asarray(Y, dtype=float))
        if self.kernel is not None:
            return np.asarray(self.kernel(X, Y), dtype=float)
        return self._rbf()(X, Y)

    def _rbf(self):
        """The RVMs' kernel with this model's γ and bounds: built once (its parameters are
        validated and derived on construction), again whenever ``gamma`` or ``bounds`` is
        reassigned."""
        rbf = self.__dict__.get("_rbf_kernel")
        if rbf is None or rbf.gamma is not self.gamma or rbf.bounds is not self.bounds:
            rbf = self.__dict__["_rbf_kernel"] = RBFKernel(gamma=self.gamma, bounds=self.bounds)
        return rbf

    def kernel_to_samples(self, x):
        """k(x_i, x) for every training input x_i: shape (n,) (empty before any sample)."""
        if self.n_samples_ == 0:
            return np.zeros(0)
        return self._k(self._X[: self._n], np.ravel(np.asarray(x, dtype=float))[None])[:, 0]

    def _reset(self, d):
        self._validate()
        self._n = 0
        self._d = d
        cap = 64
        self._X = np.empty((cap, d))
        self._Q = np.empty((cap, cap))
        self._y = np.empty(cap)
        self._theta = np.empty(cap)
        self._h = np.empty(cap)
        self._set = np.empty(cap, dtype=np.int8)
        # side of a margin SV: +1 ⇒ h = −ε, θ ∈ [0, C];  −1 ⇒ h = +ε, θ ∈ [−C, 0]
        self._side = np.zeros(cap, dtype=np.int8)
        self._b = 0.0
        self._Sidx = []  # margin SVs, in the order of R's rows 1..|S|
        self._Rm = None  # R = [[0, 1ᵀ], [1, Q_SS]]⁻¹
        self._QS = np.empty((16, cap))  # cache: row i = Q[S[i], :], for γ = βᵀQ_S·

    def _grow(self):
        cap = 2 * self._X.shape[0]
        n = self._n
        X = np.empty((cap, self._d))
        X[:n] = self._X[:n]
        self._X = X
        Q = np.empty((cap, cap))
        Q[:n, :n] = self._Q[:n, :n]
        self._Q = Q
        for name in ("_y", "_theta", "_h"):
            new = np.empty(cap)
            new[:n] = getattr(self, name)[:n]
            setattr(self, name, new)
        for name in ("_set", "_side"):
            new = np.empty(cap, dtype=np.int8)
            new[:n] = getattr(self, name)[:n]
            setattr(self, name, new)
        QS = np.empty((self._QS.shape[0], cap))
        QS[:, :n] = self._QS[:, :n]
        self._QS = QS

    # ------------------------------------------------ R matrix (rank-one updates)
    def _add_to_margin(self, k, side):
        self._side[k] = side
        S = self._Sidx
        q_kk = self._Q[k, k]
        if not S:
            # [[0, 1], [1, Q_kk]]⁻¹ = [[−Q_kk, 1], [1, 0]]
            self._Rm = np.array([[-q_kk, 1.0], [1.0, 0.0]])
        else:
            v = np.concatenate([[1.0], self._Q[S, k]])
            beta = -self._Rm @ v
            kappa = q_kk + v @ beta  # Schur complement of the enlarged system
            if not kappa > _TINY * max(q_kk, 1.0):
                # R, kept by rank-one updates, drifts when Q_SS is ill-conditioned (inputs
                # close together): κ, ≥ 0 for a kernel, can come out ≤ 0. Recompute R from
                # Q_SS and decide on the exact κ.
                self._Rm = np.linalg.inv(self._bordered(S))
                beta = -self._Rm @ v
                kappa = q_kk + v @ beta
            if not kappa > _TINY * max(q_kk, 1.0):
                raise np.linalg.LinAlgError(
                    "margin support vectors are linearly dependent in feature space "
                    "(duplicate inputs?); AOSVR needs a non-singular Q_SS")
            m = len(S) + 1
            R = np.zeros((m + 1, m + 1))
            R[:m, :m] = self._Rm
            u = np.append(beta, 1.0)
            self._Rm = R + np.outer(u, u) / kappa
        if len(S) == self._QS.shape[0]:
            QS = np.empty((2 * len(S), self._QS.shape[1]))
            QS[: len(S)] = self._QS[: len(S)]
            self._QS = QS
        self._QS[len(S), : self._n] = self._Q[k, : self._n]
        S.append(k)
        self._set[k] = _S

    def _bordered(self, S):
        """[[0, 1ᵀ], [1, Q_SS]], the matrix R inverts."""
        m = len(S)
        B = np.zeros((m + 1, m + 1))
        B[0, 1:] = B[1:, 0] = 1.0
        B[1:, 1:] = self._Q[np.ix_(S, S)]
        return B

    def _remove_from_margin(self, k):
        S = self._Sidx
        p, last = S.index(k), len(S) - 1
        R = self._Rm
        kk = p + 1  # k's row and column of R (row 0 is the bias's)
        if p != last:
            # The last margin SV takes k's place (in S, in the row cache and in R), so that
            # removing k costs O(|S|²) + O(n) rather than shifting the whole cache.
            S[p] = S[last]
            self._QS[p, : self._n] = self._QS[last, : self._n]
        S.pop()
        if not S:
            self._Rm = None
            return
        # R_II ← R_II − R_Ik R_kI / R_kk (Ma et al.), I = every row of R but k's
        if p == last:
            R_II, R_Ik, R_kI = R[:-1, :-1], R[:-1, -1], R[-1, :-1]
        else:
            I = np.arange(last + 1)
            I[kk] = last + 1  # the last row, moved into k's place
            R_II, R_Ik, R_kI = R[np.ix_(I, I)], R[I, kk], R[kk, I]
        self._Rm = R_II - np.outer(R_Ik, R_kI) / R[kk, kk]

    # ------------------------------------------------------------ bookkeeping
    def _move(self, c, unlearn):
        """Move θ_c (learn: away from 0 towards −sign(h_c)C; unlearn: to 0) keeping the
        KKT conditions of all other samples (Ma et al.)."""
        n, C, eps = self._n, float(self.C), float(self.epsilon)
        Q, theta, h, sets = self._Q, self._theta, self._h, self._set
        q = -np.sign(theta[c]) if unlearn else -np.sign(h[c])  # direction of Δθ_c
        target_c = -q * eps  # learn: the tube edge c approaches
        for _ in range(int(self.max_steps)):
            # θ_c may reach its end in the same step as another sample's event (a tie: inputs a
            # hair apart move together), which that event's branch took: c is then done
            if unlearn and abs(theta[c]) <= _TINY * C:
                theta[c] = 0.0
                return
            if not unlearn and abs(theta[c]) >= C * (1.0 - _TINY):
                theta[c] = q * C  # at the bound: an error SV, on or outside the tube
                sets[c] = _E
                return
            S = self._Sidx
            Sarr = np.asarray(S, dtype=int)
            if S:
                beta = -self._Rm @ np.concatenate([[1.0], Q[Sarr, c]])  # β = −R [1; Q_Sc]
                gam = Q[c, :n] + beta[1:] @ self._QS[: len(S), :n] + beta[0]  # γ_n
                gam[Sarr] = 0.0
                rate_c = q  # dθ_c / dL
            else:
                beta = None
                gam = np.ones(n)  # only b moves: every h shifts by Δb
                rate_c = 0.0
            dh = q * gam  # dh_n / dL, L ≥ 0 the step length

            # the smallest step at which some sample changes set (compiled: one pass over n)
            rate = q * beta[1:] if S else _NO_RATE  # dθ_S / dL
            L, kind, k = _next_event(c, unlearn, float(q), float(target_c), C, eps, theta, h, dh, sets,
                                     self._side, Sarr, rate, n)
            if kind < 0:
                raise RuntimeError("AOSVR bookkeeping found no admissible step")
            L, k = float(L), int(k)

            # --- take the step
            theta[c] += rate_c * L
            if S:
                theta[Sarr] += rate * L
                self._b += q * beta[0] * L
            else:
                self._b += q * L
            h[:n] += dh * L

            # --- move the sample that hit its boundary
            if kind == C_DONE:
                theta[c] = 0.0
                return
            if kind == C_S:
                h[c] = target_c
                self._add_to_margin(c, side=int(q))
                return
            if kind == C_E:
                theta[c] = q * C
                sets[c] = _E
                return
            if kind == C_R:
                h[c] = target_c
                theta[c] = 0.0
                sets[c] = _R
                return
            if kind == S_R:
                theta[k] = 0.0
                self._remove_from_margin(k)
                sets[k] = _R
            elif kind == S_E:
                theta[k] = C * self._side[k]
                self._remove_from_margin(k)
                sets[k] = _E
            else:  # TO_UPPER / TO_LOWER: from E or R onto the upper / lower tube edge
                h[k] = eps if kind == TO_UPPER else -eps
                self._add_to_margin(k, side=-1 if kind == TO_UPPER else 1)
        raise RuntimeError(f"AOSVR did not settle within max_steps={self.max_steps}")

    def _refresh_margins(self):
        """Recompute h = Qθ + b − y exactly (removes drift of the incremental updates)."""
        n = self._n
        nz = np.flatnonzero(self._theta[:n] != 0)
        self._h[:n] = self._theta[nz] @ self._Q[nz, :n] + self._b - self._y[:n]
        S = self._Sidx
        if S:  # margin SVs lie on the tube edge by definition
            self._h[S] = -self.epsilon * self._side[S]

    # --------------------------------------------------------------- public API
    def partial_fit(self, x, y):
        """Add one sample (x 1-D, y scalar) or several (X 2-D, y 1-D), one at a time."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if x.ndim == 2:
            y = y.ravel()
            if y.size != x.shape[0]:
                raise ValueError(f"y must have {x.shape[0]} entries, got {y.size}")
            for xi, yi in zip(x, y):
                self.partial_fit(xi, yi)
            return self
        x = x.ravel()
        if y.size != 1:
            raise ValueError(f"y must be a scalar for a single sample, got shape {y.shape}")
        if not hasattr(self, "_n"):
            self._reset(x.size)
        if x.size != self._d:
            raise ValueError(f"x must have {self._d} entries, got {x.size}")
        if self._n == self._X.shape[0]:
            self._grow()
        c = self._n
        self._X[c] = x
        kc = self._k(self._X[:c + 1], x[None])[:, 0]
        self._Q[:c + 1, c] = kc
        self._Q[c, :c + 1] = kc
        if self._Sidx:
            self._QS[: len(self._Sidx), c] = kc[self._Sidx]
        self._y[c] = float(y)
        self._theta[c] = 0.0
        self._n = c + 1
        nz = np.flatnonzero(self._theta[:c] != 0)
        self._h[c] = self._Q[nz, c] @ self._theta[nz] + self._b - self._y[c]
        self._set[c] = _OUT
        if abs(self._h[c]) <= self.epsilon:
            self._set[c] = _R
        else:
            self._move(c, unlearn=False)
        if self._n % _REFRESH_EVERY == 0:
            self._refresh_margins()
        return self

    def fit(self, X, y):
        """Train from scratch on (X, y), adding the samples in order."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        self._reset(X.shape[1])
        self.partial_fit(X, y)
        self._refresh_margins()
        return self

    def forget(self, index):
        """Decremental step: remove training sample ``index`` (later indices shift down)."""
        self._check_fitted()
        n = self._n
        c = int(index)
        if c < 0:
            c += n
        if not 0 <= c < n:
            raise IndexError(f"index {index} out of range for {n} samples")
        if self._set[c] == _S:
            self._remove_from_margin(c)
        if self._theta[c] != 0:
            self._set[c] = _OUT
            self._move(c, unlearn=True)
        # Drop row/column c: the later samples move up by one (slice copies, in place)
        self._X[c: n - 1] = self._X[c + 1: n]
        self._Q[c: n - 1, :n] = self._Q[c + 1: n, :n]
        self._Q[: n - 1, c: n - 1] = self._Q[: n - 1, c + 1: n]
        for arr in (self._y, self._theta, self._h, self._set, self._side):
            arr[c: n - 1] = arr[c + 1: n]
        m = len(self._Sidx)
        self._QS[:m, c: n - 1] = self._QS[:m, c + 1: n]
        self._n = n - 1
        self._Sidx = [j - (j > c) for j in self._Sidx]
        self._refresh_margins()
        return self

    def predict(self, X):
        """f(x) = Σ θ_i k(x_i, x) + b."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if not hasattr(self, "_n") or self._n == 0:
            return np.full(X.shape[0], 0.0)
        sv = self.support_
        if sv.size == 0:
            return np.full(X.shape[0], self._b)
        return self._k(X, self._X[sv]) @ self._theta[sv] + self._b

    def _check_fitted(self):
        if not hasattr(self, "_n"):
            raise RuntimeError("OnlineSVR has no samples yet; call partial_fit first")

    # ------------------------------------------------------------ attributes
    @property
    def n_samples_(self):
        return getattr(self, "_n", 0)

    @property
    def X_(self):
        return self._X[: self._n].copy()

    @property
    def y_(self):
        return self._y[: self._n].copy()

    @property
    def coef_(self):
        return self._theta[: self._n].copy()

    @property
    def intercept_(self):
        return float(self._b)

    @property
    def margins_(self):
        """h_i = f(x_i) − y_i."""
        return self._h[: self._n].copy()

    @property
    def support_(self):
        return np.flatnonzero(self._theta[: self._n] != 0)

    @property
    def support_vectors_(self):
        return self._X[self.support_].copy()

    @property
    def dual_coef_(self):
        return self._theta[self.support_].copy()

    @property
    def n_support_(self):
        return int(self.support_.size)

    @property
    def margin_support_(self):
        return np.flatnonzero(self._set[: self._n] == _S)

    @property
    def error_support_(self):
        return np.flatnonzero(self._set[: self._n] == _E)

    @property
    def remaining_(self):
        return np.flatnonzero(self._set[: self._n] == _R)

    # ------------------------------------------------------------- persistence
    def save_npz(self, path):
        """Save to a plain ``.npz`` (no pickle): ``__class__``, hyperparameters as JSON in
        ``__params__``, the training set, θ, b and the sets S/E/R as arrays (Q and R are
        recomputed on loading)."""
        params = _params_json(self)
        arrays = {}
        if hasattr(self, "_n"):
            n = self._n
            arrays = dict(X=self._X[:n], y=self._y[:n], theta=self._theta[:n],
                          h=self._h[:n], sets=self._set[:n], side=self._side[:n],
                          margin_order=np.asarray(self._Sidx, dtype=np.int64),
                          intercept=np.float64(self._b))
        np.savez(path, __class__=np.array(type(self).__name__),
                 __params__=np.array(json.dumps(params)), **arrays)

    @classmethod
    def load_npz(cls, path):
        """Rebuild a model saved by :meth:`save_npz`; it can keep learning/forgetting."""
        with np.load(path, allow_pickle=False) as z:
            if str(z["__class__"]) != cls.__name__:
                raise ValueError(f"{path} holds a {z['__class__']} snapshot, not {cls.__name__}")
            model = cls(**_params_from_json(str(z["__params__"])))
            if "X" not in z.files:
                return model
            X = z["X"]
            model._reset(X.shape[1])
            n = X.shape[0]
            while model._X.shape[0] < n:
                model._grow()
            model._n = n
            model._X[:n] = X
            model._Q[:n, :n] = model._k(X, X)
            model._y[:n], model._theta[:n], model._h[:n] = z["y"], z["theta"], z["h"]
            model._set[:n], model._side[:n] = z["sets"], z["side"]
            model._b = float(z["intercept"])
            order = [int(i) for i in z["margin_order"]]
        for k in order:  # rebuild R and the row cache in the saved order
            model._add_to_margin(k, int(model._side[k]))
        return model
