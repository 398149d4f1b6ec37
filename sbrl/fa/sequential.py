"""The fast sequential marginal-likelihood maximisation of Tipping & Faul (2003) — the one
implementation every RVM of sbrl fits with (batch, transfer, online, multi-output).

The dissertation uses this algorithm throughout (section 2.5, "we implement this version of
RVM"; section 3.1). Candidates are the columns φ_m of a design matrix (N × M_cand: every
training input's kernel column, plus a constant bias column); only the bases with finite
α_m are in the model. For the M in-model bases (the relevance vectors)

    Σ = (β ΦᵀΦ + A)⁻¹,  μ = β Σ Φᵀ t                                             (eq. 2.11)
    S_m = β φ_mᵀφ_m − β² φ_mᵀ Φ Σ Φᵀ φ_m,   Q_m = β φ_mᵀ t − β² φ_mᵀ Φ Σ Φᵀ t
    out of the model s_m = S_m, q_m = Q_m; in the model s_m = 1/Σ_mm − α_m, q_m = μ_m/Σ_mm
    (the identities equal to α S/(α − S), α Q/(α − S), free of their cancellation)
    l(α_m) = ½ [log α_m − log(α_m + s_m) + q_m²/(α_m + s_m)]   (section 3.1)

and L(α) has, in α_m alone, a single maximum at α_m = s_m²/(q_m² − s_m) if θ_m = q_m² − s_m > 0,
else at ∞. One iteration takes one action on one basis, the one that raises L most:

    add          (out, θ > 0):  ΔL = ½ [(Q² − S)/S + log(S/Q²)]
    re-estimate  (in, θ > 0):   ΔL = l(α_new) − l(α_old)
    delete       (in, θ ≤ 0):   ΔL = −l(α_old)

a deletion being preferred whenever one is worth more than ``tol`` (the reference
implementation, Tipping's SparseBayes v2, does the same).

**Exact evidence, monotone by construction.** Besides Σ, μ, S, Q (changed by the rank-one
formulas of Tipping & Faul's appendix), the state keeps the upper Cholesky factor R of
Σ⁻¹ = βΦᵀΦ + A (RᵀR = Σ⁻¹) and z = R⁻ᵀ Φᵀt, updated by stable O(M²) factor updates: an add
appends a column, a re-estimate is a rank-one update (or downdate) at one diagonal entry, a
delete removes a row and column and re-triangularises the rest by a rank-one update. From
them the evidence is

    L = ½ [N log β − β tᵀt + β² ‖z‖² + Σ log α_i − 2 Σ log R_ii − N log 2π]

(the identity β‖t − Φμ‖² + μᵀAμ = β(tᵀt − μᵀΦᵀt) with μ = β R⁻¹ z), O(M²) and independent of
the drift of Σ, S, Q. Every action is checked against it before it is kept: an add's S_i, Q_i
are recomputed from R first (S_i = β − ‖R⁻ᵀ β Φᵀφ_i‖², Q_i = β(φ_iᵀt − φ_iᵀΦμ)), and a
re-estimate or delete is applied to a copy of R; an action whose exact ΔL is not positive is
refused (after a full recomputation of Σ, S, Q if they were not fresh). Σ, μ, S, Q are
recomputed in full from a fresh factorisation of βΦᵀΦ + A (O(M³ + M_cand·M²)) whenever β
changes, periodically while β is fixed, whenever a basis's γ_j = 1 − α_jΣ_jj is rounding noise,
and at the end; the tracked L is compared with the fresh one each time and the number of
disagreements (more than 1e-6 · (1 + |L|)) is reported.

**Near-duplicate bases.** A candidate is not added when (a) the cosine of its column with an
in-model basis's column exceeds ``max_cosine``, or (b) S_i/β ≤ S_FLOOR: it lies numerically
in the span of the model (its S has no correct digits there). The bias basis is exempt from
(a), so a wide kernel never blocks it. (b) and the exact-evidence check of every action keep
the fit monotone and exact; (a) decides which models are reachable. Its default,
DEFAULT_MAX_COSINE = 1 − 1e-9, refuses only copies of a basis equal to rounding (a repeated
input): the evidence is flat along the α's of exact copies — two copies with α₁, α₂ act as
one basis with 1/α = 1/α₁ + 1/α₂ — so a copy adds no direction, only a degenerate ridge along
which an online fit of repeated states piles up copies. The reference implementation's
alignment test, 1 − 1e-3 (REFERENCE_MAX_COSINE), refuses near-duplicates too, and the
chapter configs use it; it narrows the model class, and on Tipping's Friedman benchmarks
(``bench/bench_friedman.py``, 100 draws each) it keeps out models that EM's RVM finds (on
Friedman #2 most of EMRVR's models hold two bases with a cosine above it) and costs evidence
and test error: at the kernel widths that cross-validation chose with it, the default raises
the mean evidence by 0.2, 1.7 and 0.5 nats on #1, #2, #3 and lowers #2's test MSE from
1.11× EMRVR's to 1.02×, at the same speed; at the wider kernels that cross-validation prefers
without it, the reference's test falls much further behind (the benchmark's diagnosis).
Our measured choice; any value from 1 − 1e-6 to 1 − 1e-9 gives the same fits there.

**Noise precision β** (eq. 2.14), β = (N − Σγ_i)/‖t − Φμ‖², γ_i = 1 − α_iΣ_ii, judged by the
exact evidence: kept only if L (fresh) does not fall, else the EM step
1/β = (‖e‖² + Σγ/β)/N, which cannot lower L, is tried, else β stays. When it is re-estimated
is the ``beta_schedule``:

- ``"converged"`` (the default): only when the α loop has converged at the current β, i.e.
  block coordinate ascent in (α, β). Our measured choice: re-estimating β at every one of the
  first iterations, while the model has one or two bases, drives β to 1/var(t) and traps the
  fit in a poor optimum (Friedman #1: 8–10 RVs and evidence 40–60 nats below the optimum
  found otherwise); holding β while the α loop converges does not (the benchmark
  ``bench/bench_friedman.py``). From a cold start (the empty model, or the one basis of
  a later start of ``RVM(n_init=...)``, at the arbitrary β₀) the intermediate α loops are
  inexact — the first stops when no action is worth ROUND_TOL_FIRST = 1 nat, each later one
  when none is worth 1 % of the last β update's gain — and only a loop at ``tol`` itself,
  followed by a β update worth no more than ``tol``, ends the fit (5× fewer iterations on
  Friedman #1 at N = 1000; each block step still raises L). A warm start (the online RVM's
  previous RVs and β, or the transfer step's bases) converges every α loop at ``tol``.
- ``"reference"``: SparseBayes's default, every iteration for the first 10, then every 5th,
  and whenever the α loop has converged.

**Stopping rule** (the reference's): the α loop at fixed β has converged when no action
raises L by more than ``tol``, or when the best action is a re-estimate with
|Δ log α| < MIN_DELTA_LOG_ALPHA (1e-3) (a deletion worth more than ``tol`` would have been
taken first); the fit has converged when the α loop has and the β update raises L by no
more than ``tol``. ``max_iter`` bounds the iterations; a fit that reaches it has not
converged (the estimators warn).

**Cost.** Candidates' columns are normalised to unit norm (undone on the results). The
inner products Φ_candᵀΦ_in are cached as rows of ``BT``: an add computes one new row, a
vector-matrix product O(N·M_cand), until a fit has computed M_cand/16 of them; it then forms
the Gram matrix Φ_candᵀΦ_cand by one matrix product (at most GRAM_MAX_CANDIDATES rows) and
reads later rows from it — the matrix product is about 15× faster per entry, so fits that add
and delete many bases (Friedman #1 at N = 1000: ~300 adds) gain, and short fits never form
it. A re-estimate changes every candidate's S and Q by a rank-one term; those changes are
deferred and applied DEFER at a time as one matrix product (adds are considered at those
points, before any delete, and before convergence is declared). An iteration costs O(M²)
plus O(M_cand·M) amortised, at matrix-product speed. The α loop runs compiled (numba; BLAS
for the products, limited to one thread by the estimators, so that fits are reproducible
bit for bit). The loops of a full recomputation (the Cholesky factor, R⁻¹, Σ = R⁻¹R⁻ᵀ) and
an add's ΣΦ_inᵀφ_i run along contiguous rows with up to four independent sums side by
side, each sum still in the textbook loop's order: they give its bits wherever the
compiler fuses multiply-adds alike in both (tests/test_rvm.py asserts the rounding bound).
The outer loop over β updates is :func:`maximise_evidence`: in Python for several outputs
sharing one β (moRVM, section 3.1.2), for the reference schedule and when the evidence path
is recorded; compiled, the same rounds (:func:`_maximise_one`), for one state otherwise —
the online RVM fits one small problem per sample, where Python's call overhead would cost
more than the fit. The two run the same operations in the same order (the compiled β update
sums in numpy's pairwise order): the same bits on the machines tried, the same actions and
values within 1e-12 asserted (tests/test_online_rvm.py).
"""

from __future__ import annotations

import warnings
from typing import List, Optional, Sequence, Tuple

import numpy as np
from numba import njit

from .posterior import LOG_2PI, JitterWarning, log_evidence_direct

__all__ = ["SparseBayesState", "maximise_evidence", "DEFAULT_MAX_COSINE", "REFERENCE_MAX_COSINE", "BETA_SCHEDULES"]

#: The reference implementation's alignment test: a candidate whose unit column has an inner
#: product above this with an in-model basis's is not added (SparseBayes: 1 − 1e-3). The
#: chapter configs (conf/fa/*.yaml) and the practice stage use it.
REFERENCE_MAX_COSINE = 1.0 - 1e-3
#: The estimators' default: only copies equal to rounding are refused (module docstring,
#: "Near-duplicate bases").
DEFAULT_MAX_COSINE = 1.0 - 1e-9
#: An out-of-model candidate with S_i ≤ S_FLOOR · β · φ_iᵀφ_i lies numerically in the span
#: of the model: its S_i (a difference of two numbers ≈ β) has no correct digits left.
S_FLOOR = 1e-8
#: The α loop has converged when the best action is a re-estimate changing log α by less.
MIN_DELTA_LOG_ALPHA = 1e-3
#: α of an initial basis whose single-basis optimum is at infinity (normalised units).
INIT_ALPHA_MAX = 1e3
#: β schedule "reference": every iteration for the first BETA_EVERY_UNTIL, then every BETA_EVERY-th.
BETA_EVERY_UNTIL = 10
BETA_EVERY = 5
BETA_SCHEDULES = ("converged", "reference")
#: Schedule "converged": the first α loop stops when no action is worth ROUND_TOL_FIRST nats,
#: each later one when none is worth ROUND_TOL_FRACTION × the last β update's gain (or tol);
#: the fit converges only after a loop at ``tol`` itself.
ROUND_TOL_FIRST = 1.0
ROUND_TOL_FRACTION = 1e-2
#: Σ, μ, S, Q are recomputed in full at least every max(REFRESH_EVERY, 4M) actions.
REFRESH_EVERY = 1000
#: Re-estimates' changes of the candidates' S, Q are applied in batches of up to DEFER.
DEFER = 16
#: The rows of BT (inner products with every candidate) of up to CACHE_ROWS deleted bases are
#: kept, so that re-adding one costs O(M_cand) instead of O(N·M_cand) (fits of N ≥ CACHE_MIN_N).
CACHE_ROWS = 64
CACHE_MIN_N = 64
#: Once an α loop has computed GRAM_AFTER_FRACTION · M_cand new columns Φ_candᵀφ_i (one
#: O(N·M_cand) vector-matrix product per add), the whole Gram matrix Φ_candᵀΦ_cand is formed
#: instead, by one matrix product (about 15× faster per entry at N = 1000), if it has at most
#: GRAM_MAX_CANDIDATES rows (8192: 512 MiB); later adds read their column from it.
GRAM_AFTER_FRACTION = 1.0 / 16.0
GRAM_AFTER_MIN = 16
GRAM_MAX_CANDIDATES = 8192
#: |L_tracked − L_fresh| above DRIFT_TOL · (1 + |L|) counts as a disagreement.
DRIFT_TOL = 1e-6

_NO_PATH = np.zeros(0)  # ``path`` of an α loop that records nothing

# status of an α loop
CONVERGED, BUDGET, GROW, FAILED, GRAM = 0, 1, 2, 3, 4
# layout of the state's small integer / float arrays
(I_M, I_FRESH, I_SINCE, I_DRIFT, I_JITTER, I_REFUSED, I_ADDS, I_REESTIMATES, I_DELETES, I_CACHE_NEXT,
 I_COLUMNS, I_GRAM_AT) = range(12)
F_BETA, F_L = range(2)

_jit = njit(cache=True, nogil=True, fastmath={"contract"})


# ======================================================================================
# Compiled kernels (explicit loops; every matrix is C-ordered)
# ======================================================================================
@_jit
def _cholesky(H, M, R):
    """R upper with RᵀR = H[:M, :M] (upper triangle read); False if a pivot is not > 0.

    R_ji = (H_ji − Σ_{k<j} R_kj R_ki) / R_jj, the subtractions in the order k = 0, 1, …
    ("right-looking": row k, once final, is subtracted from every later row, so the inner
    loop runs along contiguous rows; the same operations in the same order as the textbook
    left-looking loop, hence the same bits)."""
    for j in range(M):
        Rj = R[j]
        Hj = H[j]
        for i in range(j):
            Rj[i] = 0.0
        for i in range(j, M):
            Rj[i] = Hj[i]
    for j in range(M):
        Rj = R[j]
        s = Rj[j]
        if not s > 0.0:
            return False
        d = np.sqrt(s)
        Rj[j] = d
        for i in range(j + 1, M):
            Rj[i] = Rj[i] / d
        for k in range(j + 1, M):  # row j is final: subtract its part from rows below
            rjk = Rj[k]
            Rk = R[k]
            for i in range(k, M):
                Rk[i] -= rjk * Rj[i]
    return True


@_jit
def _forward(R, M, b, out):
    """Solve Rᵀ out = b (R upper) by rows of R (contiguous access)."""
    for i in range(M):
        out[i] = b[i]
    for k in range(M):
        out[k] /= R[k, k]
        zk = out[k]
        Rk = R[k]
        for i in range(k + 1, M):
            out[i] -= Rk[i] * zk


@_jit
def _chol_rank_one(R, M, x, p, sign):
    """R ← the factor of RᵀR + sign · x xᵀ, where x[:p] = 0 (only rows p.. change); x is
    overwritten. False (R partly changed) if a downdate loses positive definiteness."""
    for k in range(p, M):
        rkk = R[k, k]
        xk = x[k]
        r2 = rkk * rkk + xk * xk if sign > 0 else rkk * rkk - xk * xk
        if not r2 > 0.0:
            return False
        r = np.sqrt(r2)
        c = r / rkk
        s = xk / rkk
        ss = sign * s
        ic = 1.0 / c
        R[k, k] = r
        Rk = R[k]
        for j in range(k + 1, M):
            Rk[j] = (Rk[j] + ss * x[j]) * ic
            x[j] = c * x[j] - s * Rk[j]
    return True


@_jit
def _matvec(A, M, x, out):
    """out_k = Σ_{l<M} A_kl x_l, each sum in the order l = 0, 1, … (as a plain loop: the same
    bits), four rows at a time so that the four independent sums overlap."""
    k = 0
    while k + 3 < M:
        a0 = A[k]
        a1 = A[k + 1]
        a2 = A[k + 2]
        a3 = A[k + 3]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        s3 = 0.0
        for l in range(M):
            xl = x[l]
            s0 += a0[l] * xl
            s1 += a1[l] * xl
            s2 += a2[l] * xl
            s3 += a3[l] * xl
        out[k] = s0
        out[k + 1] = s1
        out[k + 2] = s2
        out[k + 3] = s3
        k += 4
    while k < M:
        a = A[k]
        s = 0.0
        for l in range(M):
            s += a[l] * x[l]
        out[k] = s
        k += 1


@_jit
def _evidence(R, M, z, alpha, beta, N, tt):
    """L = ½ [N log β − β tᵀt + β²‖z‖² + Σ log α − 2 Σ log R_ii − N log 2π] (module doc)."""
    zz = 0.0
    la = 0.0
    ld = 0.0
    for i in range(M):
        zz += z[i] * z[i]
        la += np.log(alpha[i])
        ld += np.log(R[i, i])
    return 0.5 * (N * np.log(beta) - beta * tt + beta * beta * zz + la - 2.0 * ld - N * LOG_2PI)


@_jit
def _gather_c(c, act, M, out):
    for k in range(M):
        out[k] = c[act[k]]


@_jit
def _precision(BT, act, alpha, M, beta):
    """Σ⁻¹ = βΦᵀΦ + A of the in-model bases, read off the cached inner products."""
    H = np.empty((M, M))
    for k in range(M):
        for l in range(M):
            H[k, l] = beta * BT[k, act[l]]
        H[k, k] += alpha[k]
    return H


@_jit
def _inverse_transposed(R, M):
    """(R⁻¹)ᵀ for R upper (M × M), column j of R⁻¹ by back substitution into row j:
    (R⁻¹)_jj = 1/R_jj, (R⁻¹)_ij = −Σ_{k=i+1..j} R_ik (R⁻¹)_kj / R_ii for i = j−1, …, 0.
    Four columns j..j+3 at a time: their sums over the shared range k ≤ j run side by side,
    the few later terms follow, so every sum keeps the order k = i+1, i+2, … (the bits of
    one column at a time)."""
    RiT = np.zeros((M, M))
    j = 0
    while j < M:
        w = min(4, M - j)  # columns j .. j+w−1
        for q in range(w):
            RiT[j + q, j + q] = 1.0 / R[j + q, j + q]
        for i in range(j + w - 2, j - 1, -1):  # the entries below row j of the block
            Rr = R[i]
            for q in range(i - j + 1, w):
                col = RiT[j + q]
                s = 0.0
                for k in range(i + 1, j + q + 1):
                    s += Rr[k] * col[k]
                col[i] = -s / R[i, i]
        if w == 4:
            c0 = RiT[j]
            c1 = RiT[j + 1]
            c2 = RiT[j + 2]
            c3 = RiT[j + 3]
            for i in range(j - 1, -1, -1):
                Rr = R[i]
                s0 = 0.0
                s1 = 0.0
                s2 = 0.0
                s3 = 0.0
                for k in range(i + 1, j + 1):
                    rk = Rr[k]
                    s0 += rk * c0[k]
                    s1 += rk * c1[k]
                    s2 += rk * c2[k]
                    s3 += rk * c3[k]
                s1 += Rr[j + 1] * c1[j + 1]
                s2 += Rr[j + 1] * c2[j + 1]
                s3 += Rr[j + 1] * c3[j + 1]
                s2 += Rr[j + 2] * c2[j + 2]
                s3 += Rr[j + 2] * c3[j + 2]
                s3 += Rr[j + 3] * c3[j + 3]
                d = R[i, i]
                c0[i] = -s0 / d
                c1[i] = -s1 / d
                c2[i] = -s2 / d
                c3[i] = -s3 / d
        else:
            for q in range(w):
                col = RiT[j + q]
                for i in range(j - 1, -1, -1):
                    Rr = R[i]
                    s = 0.0
                    for k in range(i + 1, j + q + 1):
                        s += Rr[k] * col[k]
                    col[i] = -s / R[i, i]
        j += w
    return RiT


@_jit
def _sym_row(Ri, M, i, Sig):
    """Σ_ij = Σ_ji = Σ_{k=j..M−1} Ri_ik Ri_jk for j ≥ i (Σ = R⁻¹R⁻ᵀ, R⁻¹ upper). Four j at
    a time, each sum still in the order k = j, j+1, …: independent accumulators keep the
    floating-point unit busy without changing a single sum."""
    a = Ri[i]
    j = i
    while j + 3 < M:
        b0 = Ri[j]
        b1 = Ri[j + 1]
        b2 = Ri[j + 2]
        b3 = Ri[j + 3]
        s0 = 0.0  # (accumulators start at 0 as in a plain loop, so that every product
        s1 = 0.0  # is fused into the same multiply-add)
        s2 = 0.0
        s0 += a[j] * b0[j]
        s0 += a[j + 1] * b0[j + 1]
        s1 += a[j + 1] * b1[j + 1]
        s0 += a[j + 2] * b0[j + 2]
        s1 += a[j + 2] * b1[j + 2]
        s2 += a[j + 2] * b2[j + 2]
        s3 = 0.0
        for k in range(j + 3, M):
            ak = a[k]
            s0 += ak * b0[k]
            s1 += ak * b1[k]
            s2 += ak * b2[k]
            s3 += ak * b3[k]
        Sig[i, j] = s0
        Sig[j, i] = s0
        Sig[i, j + 1] = s1
        Sig[j + 1, i] = s1
        Sig[i, j + 2] = s2
        Sig[j + 2, i] = s2
        Sig[i, j + 3] = s3
        Sig[j + 3, i] = s3
        j += 4
    while j < M:
        b = Ri[j]
        s = 0.0
        for k in range(j, M):
            s += a[k] * b[k]
        Sig[i, j] = s
        Sig[j, i] = s
        j += 1


@_jit
def _refresh(BT, c, dd, act, alpha, M, beta, N, tt, R, Sig, mu, z, S, Q, iv, fv):
    """Σ, μ, z, S, Q and L in full from a fresh factorisation of βΦᵀΦ + A; compares L with
    the tracked value (iv[I_DRIFT] counts disagreements). False if no factor was found."""
    Mc = c.shape[0]
    H = _precision(BT, act, alpha, M, beta)
    if not _cholesky(H, M, R):
        scale = 0.0
        for i in range(M):
            scale += abs(H[i, i])
        scale = scale / M if scale > 0.0 else 1.0
        diag = np.empty(M)
        for i in range(M):
            diag[i] = H[i, i]
        ok = False
        for ex in range(-12, 1):  # H + jitter · scale · I, jitter = 1e-12 ... 1
            for i in range(M):
                H[i, i] = diag[i] + 10.0**ex * scale
            if _cholesky(H, M, R):
                ok = True
                break
        if not ok:
            return False
        iv[I_JITTER] += 1
    cc = np.empty(M)
    _gather_c(c, act, M, cc)
    _forward(R, M, cc, z)
    # R⁻¹ (upper) and Σ = R⁻¹ R⁻ᵀ, μ = β R⁻¹ z
    RiT = _inverse_transposed(R, M)
    Ri = np.ascontiguousarray(RiT.T)
    for i in range(M):
        _sym_row(Ri, M, i, Sig)
        s = 0.0
        for k in range(i, M):
            s += Ri[i, k] * z[k]
        mu[i] = beta * s
    # S_m = β φ_mᵀφ_m − β²‖R⁻ᵀ Φ_inᵀφ_m‖², Q_m = β(c_m − Φ_inᵀφ_m · μ): W = R⁻ᵀ BT (GEMM)
    for m in range(Mc):
        S[m] = beta * dd[m]
        Q[m] = beta * c[m]
    if M > 0:
        W = np.dot(RiT, BT[:M])
        Bmu = np.dot(mu[:M], BT[:M])
        b2 = beta * beta
        for i in range(M):
            Wi = W[i]
            for m in range(Mc):
                S[m] -= b2 * Wi[m] * Wi[m]
        for m in range(Mc):
            Q[m] -= beta * Bmu[m]
    L = _evidence(R, M, z, alpha, beta, N, tt)
    if iv[I_FRESH] == 0 and abs(L - fv[F_L]) > DRIFT_TOL * (1.0 + abs(L)):
        iv[I_DRIFT] += 1
    fv[F_L] = L
    iv[I_FRESH] = 1
    iv[I_SINCE] = 0
    return True


@_jit
def _evidence_at(BT, c, act, alpha, M, beta, N, tt):
    """(ok, L) at another β for the current α, from a fresh factorisation of βΦᵀΦ + A alone
    (O(M³/3); nothing of the state changes) — how a β update is judged."""
    H = _precision(BT, act, alpha, M, beta)
    R = np.empty((M, M))
    if not _cholesky(H, M, R):
        return False, -np.inf
    cc = np.empty(M)
    z = np.empty(M)
    _gather_c(c, act, M, cc)
    _forward(R, M, cc, z)
    return True, _evidence(R, M, z, alpha, beta, N, tt)


@_jit
def _l(alpha, s, q):
    return 0.5 * (np.log(alpha) - np.log(alpha + s) + q * q / (alpha + s))


@_jit
def _flush(BT, M, U, kap, kmu, n_pending, beta, S, Q):
    """Apply the re-estimates' deferred rank-one changes of every candidate's S and Q,
    S_m += κ (β φ_mᵀΦΣ_j)², Q_m += κ μ_j β φ_mᵀΦΣ_j, with one matrix product."""
    if n_pending == 0:
        return
    V = np.dot(np.ascontiguousarray(U[:n_pending, :M]), BT[:M])
    Mc = S.shape[0]
    for r in range(n_pending):
        Vr = V[r]
        k2 = kap[r] * beta * beta
        km = kmu[r] * beta
        for m in range(Mc):
            S[m] += k2 * Vr[m] * Vr[m]
            Q[m] += km * Vr[m]


@_jit
def _alpha_loop(Phi, c, dd, usable, exempt, act, pos, alpha, mu, Sig, R, z, BT, S, Q, maxcos, blocked,
                iv, fv, N, tt, max_iter, tol, max_cos, path, cache, cache_of, cache_owner):
    """The sequential algorithm at fixed β: at most ``max_iter`` actions. Returns (status,
    iterations): CONVERGED (by the stopping rule), BUDGET (max_iter reached), GROW (an add
    needs more capacity than the state's arrays have), GRAM (an add would compute a new
    column Φ_candᵀφ_i after iv[I_GRAM_AT] of them: the caller forms the Gram matrix and calls
    again) or FAILED (no factorisation).

    Re-estimates change every candidate's S and Q by a rank-one term; those changes are
    deferred and applied together (:func:`_flush`) every DEFER re-estimates, before any add
    or delete, and before convergence is declared. In between, only in-model actions are
    considered (their s, q come from Σ and μ, which are always current)."""
    Mc = c.shape[0]
    cap = act.shape[0]
    beta = fv[F_BETA]
    M = iv[I_M]
    s_in = np.empty(cap)
    q_in = np.empty(cap)
    unrel = np.zeros(cap, dtype=np.bool_)
    r = np.empty(cap)
    vec = np.empty(cap)
    v = np.empty(Mc)
    cc = np.empty(cap)
    b_i = np.empty(cap)
    redo = np.empty(Mc, dtype=np.int64)
    R_old = np.empty((cap, cap))
    z_old = np.empty(cap)
    phi_i = np.empty(Phi.shape[0])
    U = np.empty((DEFER, cap))
    kap = np.empty(DEFER)
    kmu = np.empty(DEFER)
    n_pending = 0
    it = 0
    while it < max_iter:
        # -- in-model factors from Σ and μ; γ_j ≤ 1e-8 is rounding noise ("unreliable")
        any_unrel = False
        for p in range(M):
            d = Sig[p, p]
            raw = 1.0 / d - alpha[p]
            unrel[p] = raw <= 1e-8 / d
            any_unrel = any_unrel or unrel[p]
            s_in[p] = 1e-8 / d if unrel[p] else raw
            q_in[p] = mu[p] / d
        if any_unrel and iv[I_FRESH] == 0:
            n_pending = 0  # the recomputation replaces S, Q
            if not _refresh(BT, c, dd, act, alpha, M, beta, N, tt, R, Sig, mu, z, S, Q, iv, fv):
                return FAILED, it
            continue
        # -- the best in-model action (a deletion first when one is worth more than tol)
        kind = 0  # 1 add, 2 re-estimate, 3 delete
        bi = -1
        bp = -1
        bg = -np.inf
        ba = 0.0
        dg = -np.inf
        dp = -1
        for p in range(M):
            if unrel[p] or blocked[act[p]]:
                continue
            sp = s_in[p]
            qp = q_in[p]
            ap = alpha[p]
            th = qp * qp - sp
            if th <= 0.0:
                g = -_l(ap, sp, qp)  # delete: ΔL = −l(α_old)
                if g > dg:
                    dg, dp = g, p
            else:
                a_new = sp * sp / th
                if a_new > 0.0 and np.isfinite(a_new):
                    # re-estimate: ΔL = l(α_new) − l(α_old), with one logarithm
                    g = 0.5 * (np.log(a_new * (ap + sp) / (ap * (a_new + sp)))
                               + qp * qp * (1.0 / (a_new + sp) - 1.0 / (ap + sp)))
                    if g > bg:
                        kind, bi, bp, bg, ba = 2, act[p], p, g, a_new
        if dp >= 0 and (dg > tol or dg > bg):
            kind, bi, bp, bg, ba = 3, act[dp], dp, dg, np.inf
        small = kind == 0 or not bg > tol or (
            kind == 2 and abs(np.log(ba) - np.log(alpha[bp])) < MIN_DELTA_LOG_ALPHA)
        full = n_pending == 0 or n_pending == DEFER or small
        if full:
            _flush(BT, M, U, kap, kmu, n_pending, beta, S, Q)
            n_pending = 0
            # -- adds: out of the model, θ > 0, not in the span, not aligned with an RV
            if not (kind == 3 and dg > tol):
                for m in range(Mc):
                    if pos[m] >= 0 or not usable[m] or blocked[m]:
                        continue
                    sm = S[m]
                    qm = Q[m]
                    if not (qm * qm > sm and sm > S_FLOOR * beta * dd[m]):
                        continue
                    if not exempt[m] and maxcos[m] > max_cos:
                        continue
                    rr = qm * qm / sm
                    g = 0.5 * (rr - 1.0 - np.log(rr))
                    if g > bg:
                        kind, bi, bp, bg = 1, m, -1, g
            if kind == 0 or not bg > tol:
                return CONVERGED, it
            if kind == 2 and abs(np.log(ba) - np.log(alpha[bp])) < MIN_DELTA_LOG_ALPHA:
                return CONVERGED, it
        if kind == 3 and n_pending:
            _flush(BT, M, U, kap, kmu, n_pending, beta, S, Q)
            n_pending = 0
        # -- check the action on the exact evidence, then apply it
        L = fv[F_L]
        if kind == 1:
            i = bi
            if M == cap:
                return GROW, it
            if cache_of[i] < 0 and 0 < iv[I_GRAM_AT] <= iv[I_COLUMNS]:
                return GRAM, it
            for k in range(M):
                b_i[k] = BT[k, i]  # Φ_inᵀφ_i
                cc[k] = beta * b_i[k]
            _forward(R, M, cc, r)  # r = R⁻ᵀ β Φ_inᵀ φ_i
            rr = 0.0
            rz = 0.0
            for k in range(M):
                rr += r[k] * r[k]
                rz += r[k] * z[k]
            Si = beta * dd[i] - rr
            Qi = beta * (c[i] - rz)  # rᵀz = β φ_iᵀΦΣΦᵀt = φ_iᵀΦμ
            S[i] = Si
            Q[i] = Qi
            if not (Si > S_FLOOR * beta * dd[i] and Qi * Qi > Si):
                iv[I_REFUSED] += 1
                continue
            a_i = Si * Si / (Qi * Qi - Si)
            gain = 0.5 * ((Qi * Qi - Si) / Si + np.log(Si / (Qi * Qi)))
            if not gain > tol:
                continue  # the exact S_i, Q_i are written back: it is not chosen again
            rho = np.sqrt(a_i + Si)
            # Σ, μ (rank-one, Tipping & Faul's appendix): vec = β Σ Φ_inᵀ φ_i
            _matvec(Sig, M, b_i, vec)
            for k in range(M):
                vec[k] *= beta
            Sii = 1.0 / (a_i + Si)
            mu_i = Sii * Qi
            if cache_of[i] >= 0:  # a basis deleted earlier: its inner products are kept
                col = cache[cache_of[i]].copy()
            else:
                for n in range(Phi.shape[0]):
                    phi_i[n] = Phi[n, i]
                col = np.dot(phi_i, Phi)  # φ_mᵀ φ_i for every candidate m
                iv[I_COLUMNS] += 1
            # e_m = β (φ_mᵀφ_i − φ_mᵀΦ vec); S_m −= Σ_ii e_m², Q_m −= μ_i e_m
            if M > 0:
                Bv = np.dot(vec[:M], BT[:M])
            else:
                Bv = np.zeros(Mc)
            for m in range(Mc):
                e = beta * (col[m] - Bv[m])
                S[m] -= Sii * e * e
                Q[m] -= mu_i * e
                am = abs(col[m])  # the cosine: the columns have unit norm
                if am > maxcos[m]:
                    maxcos[m] = am
            for k in range(M):
                Sk = Sig[k]
                vk = Sii * vec[k]
                for l in range(M):
                    Sk[l] += vk * vec[l]
                Sk[M] = -vk
                Sig[M, k] = -vk
                mu[k] -= mu_i * vec[k]
            Sig[M, M] = Sii
            mu[M] = mu_i
            for m in range(Mc):
                BT[M, m] = col[m]
            for k in range(M):
                R[k, M] = r[k]
                R[M, k] = 0.0
            R[M, M] = rho
            z[M] = Qi / (beta * rho)  # (φ_iᵀt − rᵀz)/ρ
            alpha[M] = a_i
            act[M] = i
            pos[i] = M
            M += 1
            iv[I_M] = M
            fv[F_L] = L + gain
        else:
            p = bp
            j = bi
            for k in range(p, M):  # rows p.. are what a rank-one update at p changes
                for l in range(k, M):
                    R_old[k, l] = R[k, l]
            for k in range(M):
                z_old[k] = z[k]
            if kind == 2:
                d_alpha = ba - alpha[p]
                for k in range(M):
                    vec[k] = 0.0
                vec[p] = np.sqrt(abs(d_alpha))
                ok = _chol_rank_one(R, M, vec, p, 1.0 if d_alpha > 0.0 else -1.0)
                Mn = M
                a_save = alpha[p]
                alpha[p] = ba
            else:
                # delete position p: drop row and column p of R, then RᵀR of the trailing
                # block gains the old row p's tail (a rank-one update)
                for k in range(0, p):  # rows above p lose their column p
                    for l in range(p, M):
                        R_old[k, l] = R[k, l]
                for k in range(p + 1, M):
                    vec[k - 1] = R[p, k]
                for k in range(p, M - 1):
                    for l in range(M):
                        R[k, l] = R[k + 1, l]
                for k in range(M - 1):
                    for l in range(p, M - 1):
                        R[k, l] = R[k, l + 1]
                for k in range(p):
                    vec[k] = 0.0
                Mn = M - 1
                ok = _chol_rank_one(R, Mn, vec, p, 1.0)
                a_save = alpha[p]
                for k in range(p, M - 1):
                    alpha[k] = alpha[k + 1]
                    act[k] = act[k + 1]
            L_new = -np.inf
            if ok:
                _gather_c(c, act, Mn, cc)
                _forward(R, Mn, cc, z)
                L_new = _evidence(R, Mn, z, alpha, beta, N, tt)
            if not (L_new - L > 0.0):
                # refused: restore the factor (and, for a delete, the order), then look
                # again with fresh statistics, or block the basis if they were fresh
                if kind == 3:
                    for k in range(M - 1, p, -1):
                        alpha[k] = alpha[k - 1]
                        act[k] = act[k - 1]
                    act[p] = j
                    for k in range(0, p):
                        for l in range(p, M):
                            R[k, l] = R_old[k, l]
                alpha[p] = a_save
                for k in range(p, M):
                    for l in range(k, M):
                        R[k, l] = R_old[k, l]
                    for l in range(k):
                        R[k, l] = 0.0
                for k in range(M):
                    z[k] = z_old[k]
                iv[I_REFUSED] += 1
                if iv[I_FRESH] == 0:
                    n_pending = 0
                    if not _refresh(BT, c, dd, act, alpha, M, beta, N, tt, R, Sig, mu, z, S, Q, iv, fv):
                        return FAILED, it
                else:
                    blocked[j] = True
                continue
            # accepted: Σ, μ by the rank-one formulas (Σ_j = Σ's column p); S, Q of the
            # candidates deferred (re-estimate) or now (delete)
            for k in range(M):
                vec[k] = Sig[k, p]
            mu_j = mu[p]
            if kind == 2:
                kappa = 1.0 / (vec[p] + 1.0 / (ba - a_save))
                km = kappa * mu_j
                for k in range(M):
                    U[n_pending, k] = vec[k]
                kap[n_pending] = kappa
                kmu[n_pending] = km
                n_pending += 1
                for k in range(M):
                    Sk = Sig[k]
                    vk = kappa * vec[k]
                    for l in range(M):
                        Sk[l] -= vk * vec[l]
                    mu[k] -= km * vec[k]
            else:
                dj = vec[p]
                md = mu_j / dj
                v = np.dot(vec[:M], BT[:M])
                for m in range(Mc):
                    bv = beta * v[m]
                    S[m] += bv * bv / dj
                    Q[m] += md * bv
                for k in range(M):
                    Sk = Sig[k]
                    vk = vec[k] / dj
                    for l in range(M):
                        Sk[l] -= vk * vec[l]
                    mu[k] -= md * vec[k]
                S[j] = 1.0 / dj - a_save  # out of the model now: S_j = s_j, Q_j = q_j exactly
                Q[j] = mu_j / dj
                if S[j] < 0.0:
                    S[j] = 0.0
                # keep the deleted basis's inner products (bases often return), then drop
                # position p from Σ, μ, BT
                if cache.shape[0] > 0 and cache_of[j] < 0:
                    slot = iv[I_CACHE_NEXT]
                    if cache_owner[slot] >= 0:
                        cache_of[cache_owner[slot]] = -1
                    cache[slot, :] = BT[p]
                    cache_owner[slot] = j
                    cache_of[j] = slot
                    iv[I_CACHE_NEXT] = (slot + 1) % cache.shape[0]
                # the alignments the deleted basis attained are recomputed below
                n_redo = 0
                Bp = BT[p]
                for m in range(Mc):
                    if abs(Bp[m]) >= maxcos[m]:
                        redo[n_redo] = m
                        n_redo += 1
                for k in range(p, M - 1):
                    for l in range(M):
                        Sig[k, l] = Sig[k + 1, l]
                    mu[k] = mu[k + 1]
                    Bk = BT[k]
                    Bn = BT[k + 1]
                    for m in range(Mc):
                        Bk[m] = Bn[m]
                for k in range(M - 1):
                    for l in range(p, M - 1):
                        Sig[k, l] = Sig[k, l + 1]
                pos[j] = -1
                for k in range(M - 1):
                    pos[act[k]] = k
                M -= 1
                iv[I_M] = M
                for q in range(n_redo):
                    m = redo[q]
                    a_m = 0.0
                    for k in range(M):
                        a_m = max(a_m, abs(BT[k, m]))
                    maxcos[m] = a_m
            fv[F_L] = L_new
        # an action was taken
        iv[I_ADDS + kind - 1] += 1
        if kind != 2 or full:
            for m in range(Mc):
                blocked[m] = False
        iv[I_FRESH] = 0
        iv[I_SINCE] += 1
        it += 1
        if it < path.shape[0]:
            path[it] = fv[F_L]
        if iv[I_SINCE] >= max(REFRESH_EVERY, 4 * M):
            _flush(BT, M, U, kap, kmu, n_pending, beta, S, Q)
            n_pending = 0
            if not _refresh(BT, c, dd, act, alpha, M, beta, N, tt, R, Sig, mu, z, S, Q, iv, fv):
                return FAILED, it
    _flush(BT, M, U, kap, kmu, n_pending, beta, S, Q)
    return BUDGET, it


@_jit
def _beta_statistics(Phi, t, BT, c, act, alpha, mu, Sig, M, beta, N, tt):
    """What a β update needs, in one call: the exact evidence at the current β (a fresh
    factorisation, as :func:`_evidence_at`) and (Σγ_i, ‖t − Φμ‖²) of eq. 2.14."""
    ok, L = _evidence_at(BT, c, act, alpha, M, beta, N, tt)
    g, rss = _noise_statistics(Phi, t, act, alpha, mu, Sig, M)
    return ok, L, g, rss


@_jit
def _noise_statistics(Phi, t, act, alpha, mu, Sig, M):
    """(Σ_i γ_i, ‖t − Φμ‖²) of the current posterior (eq. 2.14)."""
    N = t.shape[0]
    g = 0.0
    for k in range(M):
        g += 1.0 - alpha[k] * Sig[k, k]
    rss = 0.0
    for n in range(N):
        e = t[n]
        for k in range(M):
            e -= Phi[n, act[k]] * mu[k]
        rss += e * e
    return g, rss


@_jit
def _beta_proposals(n, g, rss, beta, lo, hi):
    """MacKay's β = (N − Σγ)/‖e‖² (eq. 2.14) and the EM step 1/β = (‖e‖² + Σγ/β)/N, within
    [lo, hi] (N, Σγ and ‖e‖² pooled over the states that share β)."""
    mackay = hi if rss <= 0.0 else max(n - g, 1e-12) / rss
    em_denominator = rss + g / beta
    em = hi if em_denominator <= 0.0 else n / em_denominator
    return min(max(mackay, lo), hi), min(max(em, lo), hi)


@_jit
def _extra(extra_n, extra_rss, beta):
    """The forgotten samples' likelihood term ½[n log β − β RSS − n log 2π] (online RVM)."""
    if extra_n == 0.0:
        return 0.0
    return 0.5 * (extra_n * np.log(beta) - beta * extra_rss - extra_n * LOG_2PI)


@_jit
def _update_beta_one(Phi, t, BT, c, dd, act, alpha, mu, Sig, R, z, S, Q, blocked, iv, fv, N, tt, lo, hi,
                     extra_n, extra_rss):
    """:func:`update_beta` for one state, compiled (the same steps: the exact evidence at the
    current β from a fresh factorisation, MacKay's proposal, then EM's, each kept only if the
    exact evidence does not fall). Returns (ok, gain)."""
    M = iv[I_M]
    beta = fv[F_BETA]
    ok, L, g, rss = _beta_statistics(Phi, t, BT, c, act, alpha, mu, Sig, M, beta, N, tt)
    if not ok or abs(L - fv[F_L]) > DRIFT_TOL * (1.0 + abs(L)):
        iv[I_DRIFT] += 1
        iv[I_FRESH] = 1
        blocked[:] = False
        if not _refresh(BT, c, dd, act, alpha, M, beta, N, tt, R, Sig, mu, z, S, Q, iv, fv):
            return False, 0.0
        L = fv[F_L]
        g, rss = _noise_statistics(Phi, t, act, alpha, mu, Sig, M)
    L_old = L + _extra(extra_n, extra_rss, beta)
    mackay, em = _beta_proposals(N + extra_n, g, rss + extra_rss, beta, lo, hi)
    for trial in range(2):
        b_new = mackay if trial == 0 else em
        if b_new == beta:
            return True, 0.0
        ok, L_new = _evidence_at(BT, c, act, alpha, M, b_new, N, tt)
        if ok and L_new + _extra(extra_n, extra_rss, b_new) >= L_old:
            fv[F_BETA] = b_new
            iv[I_FRESH] = 1
            blocked[:] = False
            if not _refresh(BT, c, dd, act, alpha, M, b_new, N, tt, R, Sig, mu, z, S, Q, iv, fv):
                return False, 0.0
            return True, fv[F_L] + _extra(extra_n, extra_rss, b_new) - L_old
    return True, 0.0


@_jit
def _maximise_one(Phi, t, c, dd, usable, exempt, act, pos, alpha, mu, Sig, R, z, BT, S, Q, maxcos, blocked,
                  iv, fv, N, tt, max_iter, tol, max_cos, cache, cache_of, cache_owner, fit_beta, lo, hi,
                  extra_n, extra_rss, inexact, round_tol, it):
    """:func:`maximise_evidence` for one state and the "converged" schedule, compiled — the
    same rounds (α loop, then :func:`_update_beta_one`), for the online RVM's per-sample fits,
    where the Python loop's call overhead would cost more than the fit. Returns (status,
    iterations, round tolerance); GROW and GRAM hand back to Python to enlarge the state or form
    its Gram matrix, which calls again with the iterations and round tolerance so far."""
    no_path = np.zeros(0)
    while it < max_iter:
        status, n = _alpha_loop(Phi, c, dd, usable, exempt, act, pos, alpha, mu, Sig, R, z, BT, S, Q, maxcos,
                                blocked, iv, fv, N, tt, max_iter - it, round_tol, max_cos, no_path, cache,
                                cache_of, cache_owner)
        if status == GROW or status == GRAM or status == FAILED:
            return status, it + n, round_tol
        converged = status == CONVERGED
        it += max(n, 1 if converged else 0)
        gain = 0.0
        if fit_beta and it <= max_iter:
            ok, gain = _update_beta_one(Phi, t, BT, c, dd, act, alpha, mu, Sig, R, z, S, Q, blocked, iv, fv, N,
                                        tt, lo, hi, extra_n, extra_rss)
            if not ok:
                return FAILED, it, round_tol
        if converged and round_tol <= tol and gain <= tol:
            return CONVERGED, it, round_tol
        if inexact:
            round_tol = max(tol, ROUND_TOL_FRACTION * gain)
    return BUDGET, it, round_tol


@_jit
def _init_active(Phi, act, M, BT, pos, maxcos, dd):
    """BT rows, positions and alignments of the bases that start in the model."""
    Mc = Phi.shape[1]
    phi_i = np.empty(Phi.shape[0])
    for k in range(M):
        i = act[k]
        pos[i] = k
        for n in range(Phi.shape[0]):
            phi_i[n] = Phi[n, i]
        col = np.dot(phi_i, Phi)
        for m in range(Mc):
            BT[k, m] = col[m]
            maxcos[m] = max(maxcos[m], abs(col[m]))  # the cosine: the columns have unit norm


@_jit
def _normalise(Phi, scale, usable):
    """Scale every column of Φ to unit norm in place (Tipping & Faul: L is unchanged, α and
    w are rescaled, the algorithm is better conditioned); a column of (numerically) zero
    norm — a basis far from every input under a narrow kernel — is marked unusable."""
    N, Mc = Phi.shape
    nmax = 0.0
    for m in range(Mc):
        scale[m] = 0.0
    for n in range(N):
        row = Phi[n]
        for m in range(Mc):
            scale[m] += row[m] * row[m]
    for m in range(Mc):
        scale[m] = np.sqrt(scale[m])
        nmax = max(nmax, scale[m])
    thr = 1e-12 * max(1.0, nmax)
    for m in range(Mc):
        usable[m] = scale[m] > thr
        if not usable[m]:
            scale[m] = 1.0
    inv = 1.0 / scale
    for n in range(N):
        row = Phi[n]
        for m in range(Mc):
            row[m] *= inv[m]


def normalise_columns(Phi: np.ndarray, copy: bool = True):
    """(Φ with unit-norm columns, their norms, usable): the normalisation every state
    applies (:func:`_normalise`), for callers that share one Φ between states."""
    Phi = np.array(Phi, dtype=float, order="C") if copy else np.ascontiguousarray(Phi, dtype=float)
    scale, usable = np.empty(Phi.shape[1]), np.empty(Phi.shape[1], dtype=bool)
    _normalise(Phi, scale, usable)
    return Phi, scale, usable


@_jit
def _setup(Phi, t, normalise, scale, usable, active, alpha_raw, have_alpha, beta):
    """Everything a state starts from, in one compiled call: the unit-norm candidates (Φ is
    normalised in place when ``normalise``), Φᵀt, φ_mᵀφ_m, the in-model arrays for the bases
    ``active`` (at ``alpha_raw``, or each at its single-basis optimum α = 1/((φᵀt)² − 1/β) for
    unit φ, Tipping & Faul sec. 4) with room for max(16, 2M) of them, the cache of deleted
    bases' rows (fits of N ≥ CACHE_MIN_N) and a first full recomputation."""
    N, Mc = Phi.shape
    cap = max(1, min(Mc, max(16, 2 * active.shape[0])))
    if normalise:
        _normalise(Phi, scale, usable)
    c = np.dot(t, Phi)
    dd = np.zeros(Mc)
    for n in range(N):
        row = Phi[n]
        for m in range(Mc):
            dd[m] += row[m] * row[m]
    for m in range(Mc):
        if not usable[m]:
            dd[m] = 0.0
    tt = 0.0
    for n in range(N):
        tt += t[n] * t[n]
    M = active.shape[0]
    act = np.zeros(cap, dtype=np.int64)
    alpha = np.zeros(cap)
    for k in range(M):
        a = active[k]
        act[k] = a
        if have_alpha:
            alpha[k] = alpha_raw[k] / (scale[a] * scale[a])
        else:
            d = c[a] * c[a] - 1.0 / beta
            alpha[k] = 1.0 / d if d > 0.0 else INIT_ALPHA_MAX
    mu = np.zeros(cap)
    z = np.zeros(cap)
    Sig = np.zeros((cap, cap))
    R = np.zeros((cap, cap))
    BT = np.zeros((cap, Mc))
    pos = np.full(Mc, -1, dtype=np.int64)
    maxcos = np.zeros(Mc)
    S = np.empty(Mc)
    Q = np.empty(Mc)
    iv = np.zeros(12, dtype=np.int64)
    fv = np.zeros(2)
    iv[I_M] = M
    iv[I_FRESH] = 1  # nothing tracked yet to compare the first recomputation with
    fv[F_BETA] = beta
    _init_active(Phi, act, M, BT, pos, maxcos, dd)
    ok = _refresh(BT, c, dd, act, alpha, M, beta, N, tt, R, Sig, mu, z, S, Q, iv, fv)
    blocked = np.zeros(Mc, dtype=np.bool_)
    # the inner products Φ_candᵀφ_j of up to CACHE_ROWS deleted bases, for their return
    rows = min(CACHE_ROWS, Mc) if N >= CACHE_MIN_N else 0
    cache = np.zeros((rows, Mc))
    cache_of = np.full(Mc, -1, dtype=np.int64)
    cache_owner = np.full(rows, -1, dtype=np.int64)
    if rows > 0 and Mc <= GRAM_MAX_CANDIDATES:
        iv[I_GRAM_AT] = max(GRAM_AFTER_MIN, int(GRAM_AFTER_FRACTION * Mc))
    return (ok, c, dd, tt, act, alpha, mu, z, Sig, R, BT, pos, maxcos, S, Q, iv, fv, blocked, cache, cache_of,
            cache_owner)


@_jit
def _result(act, alpha, mu, Sig, scale, M):
    """The in-model candidates sorted by index, with α, μ, Σ in raw units."""
    order = np.argsort(act[:M])
    a_s = np.empty(M, dtype=np.int64)
    al = np.empty(M)
    m_r = np.empty(M)
    sg = np.empty((M, M))
    for i in range(M):
        pi = order[i]
        a_s[i] = act[pi]
        si = scale[act[pi]]
        al[i] = alpha[pi] * si * si
        m_r[i] = mu[pi] / si
        for j in range(M):
            pj = order[j]
            sg[i, j] = Sig[pi, pj] / (si * scale[act[pj]])
    return a_s, al, m_r, sg


@_jit
def _residuals(Phi, t, act, mu, M):
    e = t.copy()
    for n in range(Phi.shape[0]):
        row = Phi[n]
        s = 0.0
        for k in range(M):
            s += row[act[k]] * mu[k]
        e[n] -= s
    return e


# ======================================================================================
# The state and the outer loop
# ======================================================================================
class SparseBayesState:
    """The sequential algorithm's state for one target vector.

    ``Phi`` (N × M_cand) holds the candidates' columns in raw units (normalised internally;
    ``normalised=(scale, usable)`` says it already is, e.g. shared by several outputs).
    ``active`` lists the candidates that start in the model with ``alpha`` (raw units; None:
    each at its single-basis optimum α = 1/((φᵀt)² − 1/β) for unit φ, Tipping & Faul sec. 4).
    ``exempt`` marks candidates the ``max_cosine`` test never blocks (the bias).
    ``extra_n``/``extra_rss``: samples no longer stored (the online RVM) keep informing β
    through the likelihood term ½[n log β − β RSS − n log 2π] (0 for a batch fit).
    """

    def __init__(self, Phi, t, beta, beta_limits=(0.0, np.inf), active=(), alpha=None, exempt=None,
                 max_cosine=DEFAULT_MAX_COSINE, extra_n=0.0, extra_rss=0.0, normalised=None, copy=True):
        if normalised is None:
            Phi = np.array(Phi, dtype=float, order="C") if copy else np.ascontiguousarray(Phi, dtype=float)
            scale, usable = np.empty(Phi.shape[1]), np.empty(Phi.shape[1], dtype=bool)
        else:  # (scale, usable) of a Φ already normalised (shared between outputs)
            scale, usable = normalised
        t = np.ascontiguousarray(t, dtype=float)
        active = np.asarray(active, dtype=np.int64).ravel()
        if alpha is not None:
            alpha = np.asarray(alpha, dtype=float)
            if alpha.shape != active.shape:
                raise ValueError("one alpha per initial basis is needed")
        out = _setup(Phi, t, normalised is None, scale, usable, active,
                     alpha if alpha is not None else np.zeros(0), alpha is not None, float(beta))
        exempt = np.zeros(Phi.shape[1], dtype=bool) if exempt is None else np.asarray(exempt, dtype=bool)
        self._adopt(Phi, t, scale, usable, exempt, max_cosine, beta_limits, extra_n, extra_rss, out)

    @classmethod
    def _from_setup(cls, Phi, t, scale, usable, exempt, max_cosine, beta_limits, extra_n, extra_rss, out):
        """The state of what :func:`_setup` returned (``out``) for the normalised ``Phi`` and
        ``t``: for compiled callers that run the setup themselves (the online RVM's
        per-sample step)."""
        st = cls.__new__(cls)
        st._adopt(Phi, t, scale, usable, exempt, max_cosine, beta_limits, extra_n, extra_rss, out)
        return st

    def _adopt(self, Phi, t, scale, usable, exempt, max_cosine, beta_limits, extra_n, extra_rss, out) -> None:
        self.Phi, self.t, self.scale, self.usable, self.exempt = Phi, t, scale, usable, exempt
        self.N, self.n_cand = Phi.shape
        self.max_cosine = float(max_cosine)
        self.beta_limits = (float(beta_limits[0]), float(beta_limits[1]))
        self.extra_n, self.extra_rss = float(extra_n), float(extra_rss)
        (ok, self.c, self.dd, self.tt, self.act, self.alpha, self.mu, self.z, self.Sig, self.R, self.BT, self.pos,
         self.maxcos, self.S, self.Q, self.iv, self.fv, self.blocked, self.cache, self.cache_of,
         self.cache_owner) = out
        self.gram_formed = False
        self._after(ok, 0)

    def _allocate(self, cap: int) -> None:
        self.act = np.zeros(cap, dtype=np.int64)
        self.alpha = np.zeros(cap)
        self.mu = np.zeros(cap)
        self.z = np.zeros(cap)
        self.Sig = np.zeros((cap, cap))
        self.R = np.zeros((cap, cap))
        self.BT = np.zeros((cap, self.n_cand))

    def _gram(self) -> None:
        """Φ_candᵀΦ_cand in place of the cache of deleted bases' rows: every candidate's
        column is then read, not computed (one matrix product, O(N·M_cand²))."""
        self.cache = self.Phi.T @ self.Phi
        self.cache_of = np.arange(self.n_cand, dtype=np.int64)
        self.cache_owner = np.arange(self.n_cand, dtype=np.int64)
        self.iv[I_GRAM_AT] = 0
        self.gram_formed = True

    def _resume(self, status: int) -> bool:
        """Make room (GROW) or form the Gram matrix (GRAM) for the compiled loop to go on;
        False for any other status."""
        if status == GROW:
            self._grow()
        elif status == GRAM:
            self._gram()
        else:
            return False
        return True

    def _grow(self) -> None:
        """Double the capacity (the in-model arrays keep their first M entries)."""
        M, old = self.M, (self.act, self.alpha, self.mu, self.z, self.Sig, self.R, self.BT)
        self._allocate(int(min(self.n_cand, 2 * len(self.act))))
        for new, o in zip((self.act, self.alpha, self.mu, self.z), old[:4]):
            new[:M] = o[:M]
        for new, o in zip((self.Sig, self.R), old[4:6]):
            new[:M, :M] = o[:M, :M]
        self.BT[:M] = old[6][:M]

    # -- read-only views ---------------------------------------------------------------
    @property
    def M(self) -> int:
        return int(self.iv[I_M])

    @property
    def beta(self) -> float:
        return float(self.fv[F_BETA])

    @property
    def L(self) -> float:
        """The evidence of the stored samples (tracked exactly; see the module doc)."""
        return float(self.fv[F_L])

    @property
    def active(self) -> np.ndarray:
        return self.act[: self.M].copy()

    def extra_term(self, beta: float) -> float:
        return _extra(self.extra_n, self.extra_rss, float(beta))

    # -- steps -------------------------------------------------------------------------
    def refresh(self) -> None:
        """Σ, μ, S, Q, L in full from a fresh factorisation (module doc)."""
        jit0 = int(self.iv[I_JITTER])
        self.blocked[:] = False
        ok = _refresh(self.BT, self.c, self.dd, self.act, self.alpha, self.M, self.beta, self.N, self.tt, self.R,
                      self.Sig, self.mu, self.z, self.S, self.Q, self.iv, self.fv)
        self._after(ok, jit0)

    def _after(self, ok: bool, jit0: int) -> None:
        if not ok:
            raise np.linalg.LinAlgError("beta Phi'Phi + A is not positive definite even with jitter")
        if self.iv[I_JITTER] > jit0:
            warnings.warn("beta Phi'Phi + A was not numerically positive definite; factorised with a diagonal "
                          "jitter", JitterWarning, stacklevel=3)

    def alpha_loop(self, max_iter: int, tol: float, path: Optional[np.ndarray] = None) -> Tuple[int, int]:
        """Run the α loop at fixed β; returns (status, iterations)."""
        done = 0
        while True:
            jit0 = int(self.iv[I_JITTER])
            p = path[done:] if path is not None else _NO_PATH
            status, n = _alpha_loop(self.Phi, self.c, self.dd, self.usable, self.exempt, self.act, self.pos,
                                    self.alpha, self.mu, self.Sig, self.R, self.z, self.BT, self.S, self.Q,
                                    self.maxcos, self.blocked, self.iv, self.fv, self.N, self.tt,
                                    max_iter - done, float(tol), self.max_cosine, p, self.cache, self.cache_of,
                                    self.cache_owner)
            self._after(status != FAILED, jit0)
            done += n
            if not self._resume(status):
                return status, done

    def maximise(self, max_iter: int, tol: float, fit_beta: bool, inexact: bool,
                 limits: Tuple[float, float]) -> Tuple[int, bool]:
        """:func:`maximise_evidence` on this state alone (schedule "converged"), compiled."""
        it, round_tol = 0, max(tol, ROUND_TOL_FIRST) if inexact else tol
        while True:
            jit0 = int(self.iv[I_JITTER])
            status, it, round_tol = _maximise_one(
                self.Phi, self.t, self.c, self.dd, self.usable, self.exempt, self.act, self.pos, self.alpha, self.mu,
                self.Sig, self.R, self.z, self.BT, self.S, self.Q, self.maxcos, self.blocked, self.iv, self.fv,
                self.N, self.tt, int(max_iter), float(tol), self.max_cosine, self.cache, self.cache_of,
                self.cache_owner, bool(fit_beta), float(limits[0]), float(limits[1]), self.extra_n, self.extra_rss,
                bool(inexact), float(round_tol), int(it))
            self._after(status != FAILED, jit0)
            if not self._resume(status):
                return it, status == CONVERGED

    def set_beta(self, beta: float) -> None:
        self.fv[F_BETA] = float(beta)
        self.iv[I_FRESH] = 1  # L changes with β: nothing to compare the fresh value with
        self.refresh()

    def evidence_at(self, beta: float) -> float:
        """The exact evidence (with the forgotten samples' term) at ``beta`` for the current
        α, computed afresh; -inf if βΦᵀΦ + A cannot be factorised."""
        ok, L = _evidence_at(self.BT, self.c, self.act, self.alpha, self.M, float(beta), self.N, self.tt)
        return float(L) + self.extra_term(beta) if ok else -np.inf

    def beta_statistics(self) -> Tuple[float, float, float, float]:
        """(exact L, N, Σγ_i, ‖t − Φμ‖²) at the current β, the forgotten samples included
        (eq. 2.14). When the tracked L differs from the exact one by more than
        DRIFT_TOL · (1 + |L|), the disagreement is counted (diagnostics) and the state is
        recomputed in full."""
        ok, L, g, rss = _beta_statistics(self.Phi, self.t, self.BT, self.c, self.act, self.alpha, self.mu,
                                         self.Sig, self.M, self.beta, self.N, self.tt)
        if not ok or abs(L - self.L) > DRIFT_TOL * (1.0 + abs(L)):
            self.iv[I_DRIFT] += 1
            self.iv[I_FRESH] = 1  # counted here already
            self.refresh()
            L = self.L
            g, rss = _noise_statistics(self.Phi, self.t, self.act, self.alpha, self.mu, self.Sig, self.M)
        return L + self.extra_term(self.beta), self.N + self.extra_n, g, rss + self.extra_rss

    # -- results -----------------------------------------------------------------------
    def result(self):
        """(in-model candidate indices sorted, α, μ, Σ) in raw units, after a final full
        recomputation; ``self.L`` is then the evidence of that posterior."""
        if not self.iv[I_FRESH]:
            self.refresh()
        return _result(self.act, self.alpha, self.mu, self.Sig, self.scale, self.M)

    def evidence_direct(self) -> float:
        """L of the current posterior (with the forgotten samples' term) in the least-squares
        form of :func:`sbrl.fa.posterior.log_evidence_direct`, O(N·M²): accurate to rounding,
        where the tracked ``L`` — the identity through z = R⁻ᵀΦᵀt, whose β²‖z‖² cancels
        βtᵀt — carries the conditioning of Σ⁻¹ (on a near-collinear model, cond(Σ⁻¹) ≈ 2e10,
        about 4e-6 of |L|; ``bench/bench_friedman.py``). What the batch RVM reports."""
        M = self.M
        return float(log_evidence_direct(self.Phi[:, self.act[:M]], self.t, self.alpha[:M], self.beta)
                     + self.extra_term(self.beta))

    def residuals(self) -> np.ndarray:
        """t − Φμ for every stored sample."""
        return _residuals(self.Phi, self.t, self.act, self.mu, self.M)

    @property
    def diagnostics(self) -> dict:
        """Counts of the actions taken (adds, re-estimates, deletes), of full recomputations
        that disagreed with the tracked L, of jittered factorisations and of refused actions;
        the columns Φ_candᵀφ_i computed one at a time, and whether the Gram matrix was formed."""
        return {"adds": int(self.iv[I_ADDS]), "reestimates": int(self.iv[I_REESTIMATES]),
                "deletes": int(self.iv[I_DELETES]), "drift": int(self.iv[I_DRIFT]), "jitter": int(self.iv[I_JITTER]),
                "refused": int(self.iv[I_REFUSED]), "columns": int(self.iv[I_COLUMNS]),
                "gram": self.gram_formed}


def total_evidence(states: Sequence[SparseBayesState]) -> float:
    """Σ_k L_k over states sharing β, plus the forgotten samples' term (online RVM)."""
    return float(sum(st.L + st.extra_term(st.beta) for st in states))


def update_beta(states: Sequence[SparseBayesState], limits: Tuple[float, float]) -> float:
    """Re-estimate the one β the ``states`` share (one state: the usual RVM).

    MacKay's β = (Σ_k N_k − Σ_k Σ_i γ_ik) / Σ_k ‖t_k − Φμ_k‖² (eq. 2.14; for K outputs the
    moRVM's β_shared, section 3.1.2), kept only if the exact total evidence does not fall;
    otherwise the EM step 1/β = (Σ‖e‖² + Σγ/β)/ΣN (which cannot lower it); otherwise β stays.
    Returns the evidence gain."""
    beta = states[0].beta
    L_old = n = g = rss = 0.0
    for st in states:
        L_k, n_k, g_k, rss_k = st.beta_statistics()  # L exact, from a fresh factorisation
        L_old, n, g, rss = L_old + L_k, n + n_k, g + g_k, rss + rss_k
    for b_new in _beta_proposals(n, g, rss, beta, float(limits[0]), float(limits[1])):
        if b_new == beta:
            return 0.0
        L_new = sum(st.evidence_at(b_new) for st in states)
        if L_new >= L_old:
            for st in states:
                st.set_beta(b_new)
            return total_evidence(states) - L_old
    return 0.0


def maximise_evidence(states: Sequence[SparseBayesState], max_iter: int, tol: float, fit_beta: bool = True,
                      beta_schedule: str = "converged", record: bool = False,
                      beta_limits: Optional[Tuple[float, float]] = None,
                      cold_start: Optional[bool] = None) -> Tuple[int, bool, List[float]]:
    """Run the sequential algorithm on ``states`` (several share β: moRVM).

    Each round runs every state's α loop at the current β — to convergence (schedule
    "converged") or for the iterations left until the next scheduled β update
    ("reference") — then re-estimates β (:func:`update_beta`). The fit has converged when every
    α loop has and the β update gained at most ``tol``. A round with no α action counts as
    one iteration. ``cold_start`` (None: every state starts from the empty model) says the
    states start at the arbitrary β₀ rather than from a previous fit, which makes the
    intermediate α loops inexact. Returns (iterations, converged, evidence after each
    iteration if ``record``)."""
    if beta_schedule not in BETA_SCHEDULES:
        raise ValueError(f"beta_schedule must be one of {BETA_SCHEDULES} (got {beta_schedule!r})")
    limits = beta_limits if beta_limits is not None else states[0].beta_limits
    path = [total_evidence(states)] if record else []
    it = 0
    # inexact intermediate loops for a cold start (from the empty model at the arbitrary β₀);
    # a warm start (the online RVM's previous fit) converges each loop at tol
    if cold_start is None:
        cold_start = all(st.M == 0 for st in states)
    inexact = fit_beta and beta_schedule == "converged" and cold_start
    if len(states) == 1 and not record and (beta_schedule == "converged" or not fit_beta):
        it, converged = states[0].maximise(max_iter, tol, fit_beta, inexact, limits)  # the same rounds, compiled
        return it, converged, path
    round_tol = max(tol, ROUND_TOL_FIRST) if inexact else tol
    while it < max_iter:
        budget = max_iter - it
        if fit_beta and beta_schedule == "reference":
            budget = min(budget, 1 if it < BETA_EVERY_UNTIL else BETA_EVERY - it % BETA_EVERY)
        all_converged, n_max = True, 0
        rec = np.full(budget + 1, np.nan) if record else None
        for st in states:
            status, n = st.alpha_loop(budget, round_tol, rec)
            all_converged &= status == CONVERGED
            n_max = max(n_max, n)
        if record:
            if len(states) == 1:
                path.extend(float(x) + states[0].extra_term(states[0].beta) for x in rec[1: n_max + 1])
            else:
                path.extend([total_evidence(states)] * n_max)
        it += max(n_max, 1 if all_converged else 0)
        gain = update_beta(states, limits) if fit_beta and it <= max_iter else 0.0
        if record and (fit_beta or n_max == 0):
            if n_max == 0:
                path.append(total_evidence(states))
            else:
                path[-1] = total_evidence(states)
        if all_converged and round_tol <= tol and gain <= tol:
            return it, True, path
        if inexact:
            round_tol = max(tol, ROUND_TOL_FRACTION * gain)
    return it, False, path
