"""Benchmark: sbrl's RVM against sklearn-rvm's EMRVR and scikit-learn's SVR on Friedman #1-#3,
the protocol of Tipping (2001), "Sparse Bayesian learning and the relevance vector machine",
JMLR 1:211-244, Table 2.

    python bench/bench_friedman.py [--problems friedman1 friedman2 friedman3] [--draws 100]
                                   [--svr-draws 10] [--sections accuracy speed]
                                   [--out bench/results/friedman.md] [--blas-threads N]

Data (per problem, draw k = 0 .. draws-1, seed k; 100 draws, Tipping's 100 repetitions — the
two RVMs on every draw, SVR, whose grid search takes ~25 s a draw, on the first ``--svr-draws``):
- ``sklearn.datasets.make_friedman1/2/3``; Friedman #1 with its default 10 inputs (5 relevant).
- 240 training points, ``make_friedmanX(240, noise=sd, random_state=k)``, with Gaussian noise
  of standard deviation sd = 1.0 for #1 and, for #2 and #3, a 3:1 signal-to-noise ratio in
  standard deviations (as in Tipping 2001; Friedman 1991): sd = std(noise-free target) / 3,
  that std computed once from 100,000 noise-free points (random_state=12345; printed).
- 1000 test points, ``make_friedmanX(1000, noise=0.0, random_state=10_000 + k)``: the test
  targets are NOISE-FREE and the error reported is the mean squared error against them —
  Tipping's choice too, as far as his numbers show: with noise as here his Friedman #2
  errors, ~4000, are far below the noise variance sd² ≈ 15,900, so they cannot be errors on
  noisy targets.
- Inputs are standardised with the training mean/std (StandardScaler fitted on the 240
  training inputs only) for every method; targets are used as given.

Kernel: k(x, x') = exp(-γ‖x − x'‖²) on the standardised inputs, every training input a
candidate basis, plus a bias — sbrl ``RBFKernel(gamma)`` with ``bounds=None``, EMRVR
``gamma=`` and SVR ``gamma=`` all use this convention (no factor ½).

Width and SVR parameters are chosen by cross-validation on the training data only, with the
same 5 folds (``KFold(5, shuffle=True, random_state=k)``) for every search:
- RVM: 5-fold CV of ``sbrl.fa.RVM`` over γ ∈ RVM_GAMMAS = logspace(-3, 0, 10) by mean
  validation MSE. The chosen γ is used for BOTH sbrl's RVM and EMRVR, so that their log
  evidences are on the same kernel and comparable. A γ at the edge of the grid is flagged.
- SVR: ``GridSearchCV`` (neg. MSE) over γ ∈ SVR_GAMMAS = logspace(-3, 0, 7),
  C ∈ std(y_train) × {0.1, 1, 10, 100, 1000} and
  ε ∈ std(y_train) × {0.01, 0.1, 0.2, 0.4, 0.8} (C and ε relative to the target scale so
  that one grid fits all three problems, whose targets differ by 10³). C = 10⁴·std was
  dropped to keep the run time reasonable: libsvm converges slowly at large C, and it took
  168 of the 192 s of a Friedman #2 grid search while lowering the best CV MSE by ~3 %
  (Friedman #1, draw 0). C is often chosen at the top of the grid; such choices are
  flagged ("edge") in the per-draw table.

Methods, final fit on the 240 training points with the chosen parameters:
- ``sbrl.RVM``  — ``RVM(gamma=γ, bias=True)``, library defaults otherwise (max_iter, tol;
  whatever they are at the time of the run — they are printed).
- ``EMRVR``     — ``EMRVR(kernel="rbf", gamma=γ)``, its defaults: bias_used=True, tol=1e-3
  (on the largest change of log α), max_iter=5000, threshold_alpha=1e9 (pruning); its
  iteration count is not exposed.
- ``SVR``       — ``sklearn.svm.SVR(kernel="rbf", gamma, C, epsilon)`` from the grid search.

Reported per method and draw: test MSE; number of basis functions (kernel bases kept PLUS
the bias when it is in the model — sbrl: len(relevance_vectors_) + 1 if intercept_alpha_ is
finite; EMRVR: len(relevance_) + 1 if bias_used (its relevance_ indexes the kernel columns
only, the bias is column 0 of Phi_/alpha_/mu_); SVR: len(support_), whose intercept is not
a basis); wall time of the final fit only (not the CV); for the two RVMs the log evidence
    L = log N(t | 0, β⁻¹I + Φ A⁻¹ Φᵀ)
computed by :func:`log_evidence` (sbrl's ``posterior.log_evidence_direct``: a QR
factorisation of the stacked design B = [√βΦ; √A], BᵀB = Σ⁻¹, with log|C| = −N log β −
Σ log α + 2 Σ log|R_ii| and tᵀC⁻¹t = min_w ‖[√β t; 0] − B w‖²), from each model's fitted
attributes, on the same design for both: the raw kernel columns k(·, x_n) plus a column of
ones. Not from the N × N covariance C itself: its Cholesky carries cond(C) into L, and on a
near-collinear model (Friedman #3, draw 74, cond(Σ⁻¹) ≈ 2e10) that form lands 4.8e-5 nats
(5e-6 of |L|) from a 50-digit evaluation, the QR form 3e-11 (tests/test_bench_friedman.py
checks it against scipy's Gaussian density). Bases outside a model have α = ∞ and drop out
of Φ A⁻¹ Φᵀ, so evaluating on the kept columns is the same as on the full N × (N + 1)
design. sbrl's α are in raw units (``alpha_``, ``intercept_alpha_``); EMRVR works on K / s
with s = sqrt(ΣK / N²) (its ``_scale``), so its α are converted, α_raw = α s², and its
weights, w_raw = μ / s. Both designs are checked: sbrl's and EMRVR's predictions are
reconstructed from the design and their weights, EMRVR's stored Phi_ is compared with the
rebuilt one, and EMRVR's μ is recomputed from (Φ, α, β). sbrl's own
``log_marginal_likelihood_`` is shown beside the independent value, recomputed from its
fitted RVs, α and β on the raw design (they must agree, to 1e-6 relative: smaller
differences could not decide the comparison with EMRVR), with its ``n_iter_`` and
``converged_`` (None when the attribute does not exist).

Targets (PASS/FAIL, printed): sbrl MSE ≤ 1.03 × EMRVR MSE (means over draws, per problem);
sbrl evidence ≥ EMRVR evidence on the same kernel (per draw, within 1e-6·|L|).

Diagnosis of the evidence comparison (printed, not a target) — both RVMs end in a local
maximum of L, and which one is partly chance and partly the model class:
- sbrl refitted from PERTURBED_STARTS initial β's, β₀·(1 + PERTURBATION·z), z ~ N(0, 1): the
  spread of the optima that rounding-level changes of the start lead to, and whether
  EMRVR's L lies above their median;
- the largest cosine between two of EMRVR's kernel bases: EMRVR has no near-duplicate
  guard, and sbrl's RVM by default refuses only copies equal to rounding (``max_cosine``
  1 − 1e-9); a model with a pair above the reference's alignment test (``max_cosine``
  1 − 1e-3, what the chapter configs use) is one that sbrl with that guard never builds;
- sbrl with the reference's guard (``max_cosine=REFERENCE_MAX_COSINE``), the narrower model
  class of the chapter configs;
- sbrl with N_INIT starts (``RVM(n_init=N_INIT)``, not the default): the best of the paper's
  initialisation and N_INIT − 1 fits begun from the next-ranked candidates — what a few
  starts buy against the local optima, and at what cost (its fit time is in the summary
  table and, at N = 1000, in the speed table).

Speed section (Friedman #1, the γ chosen for draw 0): at N = 1000 training points, the fit
time of sbrl (best of 3) against EMRVR (1 fit), target ratio ≥ 20× (sbrl with N_INIT starts
beside, not a target); at N = 5000, sbrl's fit
time (target ≤ 10 s) and peak memory (target ≤ 1 GiB), in fresh subprocesses of this
script: the peak resident set size (``getrusage(RUSAGE_SELF).ru_maxrss`` reported by the
child) of a process that imports, builds the data and fits, minus that of one that only
imports and builds the data.

Times are wall-clock (``time.perf_counter``); the machine's cores and load average are
printed first, since another process on a 2-core machine slows everything down.
``--blas-threads N`` caps the BLAS/OpenMP threads (threadpoolctl; the subprocesses get the
matching environment variables) — EMRVR's N × N algebra is multithreaded, sbrl limits
itself to one BLAS thread. Exit status is 0 whether or not the targets are met.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Optional

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from sklearn.datasets import make_friedman1, make_friedman2, make_friedman3  # noqa: E402
from sklearn.metrics.pairwise import rbf_kernel  # noqa: E402
from sklearn.model_selection import GridSearchCV, KFold  # noqa: E402
from sklearn.preprocessing import StandardScaler  # noqa: E402
from sklearn.svm import SVR  # noqa: E402

from sbrl.fa import RVM  # noqa: E402
from sbrl.fa.posterior import clipped_initial_beta  # noqa: E402
from sbrl.fa.posterior import log_evidence_direct as log_evidence  # noqa: E402
from sbrl.fa.sequential import REFERENCE_MAX_COSINE  # noqa: E402
from _emrvr import fit_emrvr_timed  # noqa: E402  (bench/, the script's own folder)

N_TRAIN, N_TEST = 240, 1000  # Tipping (2001), Table 2: 240 training, 1000 test examples
N_FOLDS = 5
TEST_SEED_OFFSET = 10_000
STD_SAMPLE, STD_SEED = 100_000, 12345
#: RBF widths searched for the RVM (γ of exp(-γ‖x − x'‖²) on standardised inputs).
RVM_GAMMAS = np.logspace(-3, 0, 10)
#: SVR grid: γ absolute; C and ε as multiples of std(y_train).
SVR_GAMMAS = np.logspace(-3, 0, 7)
SVR_C_REL = np.array([0.1, 1.0, 10.0, 100.0, 1e3])
SVR_EPS_REL = np.array([0.01, 0.1, 0.2, 0.4, 0.8])
#: Targets.
MSE_FACTOR = 1.03
EVIDENCE_REL_TOL = 1e-6
SPEED_N, SPEED_RATIO = 1000, 20.0
BIG_N, BIG_SECONDS, BIG_MEMORY_MIB = 5000, 10.0, 1024.0
#: Diagnosis of the per-draw evidence comparison: sbrl refitted from PERTURBED_STARTS initial
#: β's a relative PERTURBATION apart (a few thousand units in the last place).
PERTURBED_STARTS, PERTURBATION = 20, 1e-12
#: ... and sbrl with this many starts (RVM's n_init; the default is 1).
N_INIT = 5

#: Tipping (2001), Table 2 (means over 100 repetitions): (error, number of vectors).
#: NOT verified against the paper here: the search tool found the paper but not its table text.
TIPPING_2001 = {
    "friedman1": {"SVM": (2.92, 116.6), "RVM": (2.80, 59.4)},
    "friedman2": {"SVM": (4140.0, 110.3), "RVM": (3505.0, 6.9)},
    "friedman3": {"SVM": (0.0202, 106.5), "RVM": (0.0164, 11.5)},
}


@dataclass(frozen=True)
class Problem:
    name: str
    title: str
    make: Callable
    noise_sd: Optional[float]  # None: a 3:1 signal-to-noise ratio (std(f) / 3)


PROBLEMS = {
    "friedman1": Problem("friedman1", "Friedman #1", make_friedman1, 1.0),
    "friedman2": Problem("friedman2", "Friedman #2", make_friedman2, None),
    "friedman3": Problem("friedman3", "Friedman #3", make_friedman3, None),
}


# ----------------------------------------------------------------------------------------
# Output
# ----------------------------------------------------------------------------------------
class Report:
    """Markdown lines are printed and kept for ``--out``; progress lines are only printed."""

    def __init__(self):
        self.lines: List[str] = []

    def md(self, line: str = "") -> None:
        self.lines.append(line)
        print(line, flush=True)

    def progress(self, line: str) -> None:
        print(f"  .. {line}", flush=True)

    def check(self, ok: bool, text: str) -> bool:
        self.md(f"- **{'PASS' if ok else 'FAIL'}** {text}")
        return ok

    def write(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("\n".join(self.lines) + "\n")


def fmt(x: float) -> str:
    """4 significant digits (the problems' errors range from 0.01 to 10⁴)."""
    return "—" if x is None or not np.isfinite(x) else f"{x:.4g}"


def mean_se(values) -> str:
    v = np.asarray(values, dtype=float)
    se = v.std(ddof=1) / np.sqrt(len(v)) if len(v) > 1 else float("nan")
    return f"{fmt(v.mean())} ± {fmt(se)}" if len(v) > 1 else fmt(v.mean())


# ----------------------------------------------------------------------------------------
# Data
# ----------------------------------------------------------------------------------------
def noise_free_std(problem: Problem) -> float:
    """std of the noise-free target over STD_SAMPLE inputs (fixed seed)."""
    _, f = problem.make(n_samples=STD_SAMPLE, noise=0.0, random_state=STD_SEED)
    return float(np.std(f))


def train_noise_sd(problem: Problem) -> float:
    # Tipping (2001): Friedman #1 with unit-variance noise; #2 and #3 with noise at a 3:1
    # signal-to-noise ratio (ratio of standard deviations).
    return problem.noise_sd if problem.noise_sd is not None else noise_free_std(problem) / 3.0


def draw_data(problem: Problem, seed: int, noise_sd: float, n_train: int = N_TRAIN, n_test: int = N_TEST):
    """Standardised noisy training data and standardised inputs with noise-free targets for
    testing: (X_train, y_train, X_test, f_test)."""
    X, y = problem.make(n_samples=n_train, noise=noise_sd, random_state=seed)
    scaler = StandardScaler().fit(X)  # training inputs only
    if n_test == 0:
        return scaler.transform(X), y, None, None
    Xt, ft = problem.make(n_samples=n_test, noise=0.0, random_state=TEST_SEED_OFFSET + seed)
    return scaler.transform(X), y, scaler.transform(Xt), ft


def rbf_design(X: np.ndarray, centres: np.ndarray, gamma: float, bias: bool) -> np.ndarray:
    """[k(x_n, c_j)]_{n,j} (raw kernel columns, scikit-learn's rbf_kernel) plus a ones
    column last when ``bias``."""
    K = rbf_kernel(X, centres, gamma=gamma) if len(centres) else np.zeros((X.shape[0], 0))
    return np.hstack([K, np.ones((X.shape[0], 1))]) if bias else K


# ----------------------------------------------------------------------------------------
# Methods
# ----------------------------------------------------------------------------------------
@dataclass
class Fit:
    mse: float
    n_basis: int
    seconds: float
    evidence: float = float("nan")  # the independent log_evidence
    extra: Dict[str, object] = field(default_factory=dict)


def sbrl_attributes(m) -> Dict[str, object]:
    max_iter = getattr(m, "max_iter", None)
    n_iter = getattr(m, "n_iter_", None)
    conv = getattr(m, "converged_", None)
    return {"n_iter": n_iter, "converged": conv, "max_iter": max_iter}


def sbrl_design(m, X):
    """sbrl's in-model design (raw kernel columns, then the bias if in the model), its α, and
    its weights."""
    has_bias = bool(np.isfinite(m.intercept_alpha_))
    Phi = rbf_design(X, m.relevance_vectors_, m.gamma, has_bias)
    alpha = np.concatenate([m.alpha_, [m.intercept_alpha_]]) if has_bias else np.asarray(m.alpha_)
    w = np.concatenate([m.coef_, [m.intercept_]]) if has_bias else np.asarray(m.coef_)
    return Phi, alpha, w, has_bias


def scored_fit(m, Phi, alpha, y, Xt, ft, n_basis: int, seconds: float, extra) -> Fit:
    """A fitted RVM's test MSE against the noise-free ``ft`` and its log evidence on its own
    in-model design ``Phi`` (raw kernel units), with what else the table reports."""
    return Fit(mse=float(np.mean((m.predict(Xt) - ft) ** 2)), n_basis=n_basis, seconds=seconds,
               evidence=log_evidence(Phi, y, alpha, m.beta_), extra=extra)


def fit_sbrl(X, y, Xt, ft, gamma, **params) -> Fit:
    t0 = time.perf_counter()
    m = RVM(gamma=gamma, bias=True, **params).fit(X, y)
    dt = time.perf_counter() - t0
    Phi, alpha, w, has_bias = sbrl_design(m, X)
    recon = float(np.max(np.abs(Phi @ w - m.predict(X)))) / max(float(np.std(y)), 1e-300)
    extra = sbrl_attributes(m)
    extra.update(own_L=float(m.log_marginal_likelihood_), recon=recon, beta=float(m.beta_))
    return scored_fit(m, Phi, alpha, y, Xt, ft, len(m.relevance_vectors_) + int(has_bias), dt, extra)


def emrvr_design(m, X, gamma):
    """EMRVR's in-model design in raw kernel units, α and weights converted from its scaled
    design [1, K/s] (bias first) to [K, 1] (bias last); plus the checks of that design."""
    K_full = rbf_kernel(X, X, gamma=gamma)
    s = float(np.sqrt(np.sum(K_full) / X.shape[0] ** 2))  # its PRoNTO scaling, recomputed
    rel = np.asarray(m.relevance_, dtype=int)
    bias = bool(m.bias_used)
    alpha_k, mu_k = (m.alpha_[1:], m.mu_[1:]) if bias else (m.alpha_, m.mu_)
    Phi = K_full[:, rel]
    alpha, w = alpha_k * s**2, mu_k / s
    if bias:
        Phi = np.hstack([Phi, np.ones((X.shape[0], 1))])
        alpha, w = np.append(alpha, m.alpha_[0]), np.append(w, m.mu_[0])
    # Checks: its stored design equals the rebuilt scaled one; its scale is ours.
    scaled = np.hstack([np.ones((X.shape[0], 1)), K_full[:, rel] / s]) if bias else K_full[:, rel] / s
    checks = {
        "scale_rel": abs(s - float(getattr(m, "_scale", np.nan))) / s,
        "Phi_diff": float(np.max(np.abs(scaled - m.Phi_))) if m.Phi_.shape == scaled.shape else float("inf"),
    }
    return Phi, alpha, w, bias, checks


def fit_emrvr(X, y, Xt, ft, gamma) -> Fit:
    m, dt = fit_emrvr_timed(X, y, gamma)
    Phi, alpha, w, bias, checks = emrvr_design(m, X, gamma)
    scale_y = max(float(np.std(y)), 1e-300)
    checks["recon"] = float(np.max(np.abs(Phi @ w - m.predict(X)))) / scale_y
    # μ recomputed from (Φ, α, β): EMRVR's μ_ is the posterior mean at the α before its last
    # update, so this agrees to the convergence tolerance, not to rounding.
    H = m.beta_ * Phi.T @ Phi + np.diag(alpha)
    mu = m.beta_ * np.linalg.solve(H, Phi.T @ y)
    checks["mu_fit_diff"] = float(np.max(np.abs(Phi @ mu - Phi @ w))) / scale_y
    checks.update(beta=float(m.beta_), tol=float(m.tol), max_iter=int(m.max_iter))
    checks["max_cosine"] = largest_cosine(Phi[:, : len(m.relevance_)])
    return scored_fit(m, Phi, alpha, y, Xt, ft, len(m.relevance_) + int(bias), dt, checks)


def largest_cosine(K_cols: np.ndarray) -> float:
    """The largest cosine between two of the columns (kernel bases) of a model: a model
    with one above sbrl's ``max_cosine`` is one that its near-duplicate guard never builds."""
    if K_cols.shape[1] < 2:
        return float("nan")
    U = K_cols / np.linalg.norm(K_cols, axis=0)
    C = U.T @ U
    np.fill_diagonal(C, -np.inf)
    return float(C.max())


def perturbed_evidence(X, y, Xt, ft, gamma, n_starts: int, seed: int) -> np.ndarray:
    """The independent log evidence of ``n_starts`` sbrl fits that differ only in the initial
    noise precision, β₀ × (1 + PERTURBATION·z), z ~ N(0, 1): how far apart rounding-level
    changes of the start put the local optimum that the sequential algorithm reaches."""
    b0 = clipped_initial_beta(None, y)
    z = np.random.default_rng(seed).standard_normal(n_starts)
    return np.array([fit_sbrl(X, y, Xt, ft, gamma, beta_init=b0 * (1.0 + PERTURBATION * zj)).evidence for zj in z])


def evidence_margin(L: np.ndarray, L_emrvr: np.ndarray):
    """Per-draw comparison with EMRVR's evidence: (draws with L ≥ L_EMRVR within
    EVIDENCE_REL_TOL·|L_EMRVR|, the differences L − L_EMRVR, their standard error)."""
    d = L - L_emrvr
    wins = int(np.sum(d >= -EVIDENCE_REL_TOL * np.abs(L_emrvr)))
    se = d.std(ddof=1) / np.sqrt(len(d)) if len(d) > 1 else float("nan")
    return wins, d, se


def svr_grid(y) -> Dict[str, np.ndarray]:
    s = float(np.std(y))
    return {"gamma": SVR_GAMMAS, "C": s * SVR_C_REL, "epsilon": s * SVR_EPS_REL}


def fit_svr(X, y, Xt, ft, folds) -> Fit:
    search = GridSearchCV(
        SVR(kernel="rbf"), svr_grid(y), cv=folds, scoring="neg_mean_squared_error", n_jobs=1, refit=False
    ).fit(X, y)
    p = search.best_params_
    m = SVR(kernel="rbf", **p)
    t0 = time.perf_counter()
    m.fit(X, y)
    dt = time.perf_counter() - t0
    s = float(np.std(y))
    params = {"gamma": p["gamma"], "C/std": p["C"] / s, "eps/std": p["epsilon"] / s}
    grids = {"gamma": SVR_GAMMAS, "C/std": SVR_C_REL, "eps/std": SVR_EPS_REL}
    edge = [k for k, g in grids.items() if np.isclose(params[k], [g[0], g[-1]], rtol=1e-9).any()]
    return Fit(float(np.mean((m.predict(Xt) - ft) ** 2)), len(m.support_), dt, extra={"params": params, "edge": edge})


def choose_gamma_rvm(X, y, folds):
    """γ of RVM_GAMMAS with the lowest 5-fold CV MSE of sbrl's RVM (Tipping 2001: the
    kernel width chosen by 5-fold cross-validation); returns (γ, CV MSE per γ)."""
    cv = []
    for g in RVM_GAMMAS:
        err = [
            np.mean((RVM(gamma=g, bias=True).fit(X[tr], y[tr]).predict(X[va]) - y[va]) ** 2)
            for tr, va in folds.split(X)
        ]
        cv.append(float(np.mean(err)))
    return float(RVM_GAMMAS[int(np.argmin(cv))]), np.asarray(cv)


def diagnose_evidence(rows, Ls: np.ndarray, Le: np.ndarray, rep: Report) -> None:
    """Not a target: what the per-draw comparison of two local optima is worth (see the
    module docstring); the per-draw values are in the table above."""
    n = len(rows)
    Lp = [r["perturbed"] for r in rows]
    spread = np.array([p.max() - p.min() for p in Lp])
    above = int(sum(Le[k] > np.median(Lp[k]) for k in range(n)))
    cos = np.array([r["EMRVR"].extra["max_cosine"] for r in rows])
    outside = int(np.sum(cos > REFERENCE_MAX_COSINE))
    wins, d, se = evidence_margin(np.array([r["sbrl_guard"].evidence for r in rows]), Le)
    mo, me = np.mean([r["sbrl_guard"].mse for r in rows]), np.mean([r["EMRVR"].mse for r in rows])
    rep.md(f"  - Diagnosis (not a target). Perturbed starts ({PERTURBED_STARTS} initial β's, "
           f"β₀·(1 + {PERTURBATION:g}·z)): sbrl's L spreads over {np.median(spread):.2f} nats (median over "
           f"draws; max {spread.max():.2f}; all starts within 0.01 nats on {int(np.sum(spread <= 0.01))}/{n} "
           f"draws); EMRVR's L is above the median of sbrl's perturbed fits on {above}/{n} draws.")
    rep.md(f"  - EMRVR's model holds two kernel bases with a cosine above the reference's alignment test "
           f"{REFERENCE_MAX_COSINE:g} on {outside}/{n} draws. sbrl with that guard (max_cosine="
           f"{REFERENCE_MAX_COSINE:g}, the chapter configs' narrower model class): evidence ≥ EMRVR's on "
           f"{wins}/{n} draws (mean L − L_EMRVR {d.mean():+.3f} ± "
           f"{se:.2f} s.e.; min {d.min():+.3f}); "
           f"test MSE {fmt(mo)}, {mo / me:.3f}× EMRVR's.")
    wins, d, se = evidence_margin(np.array([r["sbrl_starts"].evidence for r in rows]), Le)
    mo = np.mean([r["sbrl_starts"].mse for r in rows])
    cost = np.mean([r["sbrl_starts"].seconds for r in rows]) / np.mean([r["sbrl"].seconds for r in rows])
    rep.md(f"  - sbrl with {N_INIT} starts (n_init={N_INIT}, not the default): evidence ≥ EMRVR's on {wins}/{n} "
           f"draws (mean L − L_EMRVR {d.mean():+.3f} ± {se:.2f} s.e.; min {d.min():+.3f}); test MSE {fmt(mo)}, "
           f"{mo / me:.3f}× EMRVR's; mean fit time {cost:.1f}× the default's.")
    # the comparison by kernel width: where EMRVR breaks down, the means above hide it
    g = np.array([r["gamma"] for r in rows])
    Ms, Me = (np.array([r[name].mse for r in rows]) for name in ("sbrl", "EMRVR"))
    parts = []
    for gk in np.unique(g):
        k = g == gk
        wins_k, d_k, _ = evidence_margin(Ls[k], Le[k])
        ratio = Ms[k].mean() / Me[k].mean()
        parts.append(f"γ = {gk:.3g}: {int(k.sum())} draws, mean L − L_EMRVR {d_k.mean():+.2f}, ≥ on {wins_k}, "
                     f"MSE {ratio:.3f}× EMRVR's")
    rep.md("  - By the γ the CV chose (sbrl, library defaults): " + "; ".join(parts) + ".")


# ----------------------------------------------------------------------------------------
# Accuracy section (Tipping 2001, Table 2)
# ----------------------------------------------------------------------------------------
def accuracy_problem(problem: Problem, n_draws: int, n_svr: int, rep: Report):
    sd_f = noise_free_std(problem)
    sd = train_noise_sd(problem)
    rep.md()
    rep.md(f"## {problem.title}")
    rep.md()
    how = "fixed" if problem.noise_sd is not None else "std(f)/3, a 3:1 signal-to-noise ratio"
    rep.md(f"std of the noise-free target over {STD_SAMPLE} points (seed {STD_SEED}): {sd_f:.6g}; "
           f"training noise sd = {sd:.6g} ({how}); {n_draws} draws of {N_TRAIN} train / {N_TEST} noise-free test "
           f"(SVR on the first {min(n_svr, n_draws)}).")
    rows = []
    t_problem = time.perf_counter()
    for k in range(n_draws):
        t0 = time.perf_counter()
        X, y, Xt, ft = draw_data(problem, k, sd)
        folds = KFold(N_FOLDS, shuffle=True, random_state=k)
        gamma, cv = choose_gamma_rvm(X, y, folds)
        t_cv = time.perf_counter() - t0
        res = {"gamma": gamma, "gamma_edge": gamma in (RVM_GAMMAS[0], RVM_GAMMAS[-1]), "cv": cv}
        res["sbrl"] = fit_sbrl(X, y, Xt, ft, gamma)
        res["EMRVR"] = fit_emrvr(X, y, Xt, ft, gamma)
        res["sbrl_guard"] = fit_sbrl(X, y, Xt, ft, gamma, max_cosine=REFERENCE_MAX_COSINE)
        res["sbrl_starts"] = fit_sbrl(X, y, Xt, ft, gamma, n_init=N_INIT)
        res["perturbed"] = perturbed_evidence(X, y, Xt, ft, gamma, PERTURBED_STARTS, TEST_SEED_OFFSET + k)
        t1 = time.perf_counter()
        res["SVR"] = fit_svr(X, y, Xt, ft, folds) if k < n_svr else None
        t_svr = time.perf_counter() - t1
        rows.append(res)
        s, e, v = res["sbrl"], res["EMRVR"], res["SVR"]
        rep.progress(
            f"{problem.name} draw {k}: γ={gamma:.3g}{' (grid edge)' if res['gamma_edge'] else ''} "
            f"[RVM CV {t_cv:.1f} s, SVR grid {t_svr:.1f} s] MSE sbrl {fmt(s.mse)} / EMRVR {fmt(e.mse)} / "
            f"SVR {fmt(v.mse if v else None)}; #basis {s.n_basis}/{e.n_basis}/{v.n_basis if v else '—'}; "
            f"L sbrl {s.evidence:.2f} (own {s.extra['own_L']:.2f}) EMRVR {e.evidence:.2f}; "
            f"total {time.perf_counter() - t_problem:.0f} s"
        )
    return rows, summarise_problem(problem, rows, rep)


def summarise_problem(problem: Problem, rows, rep: Report):
    methods = ("sbrl", "sbrl_starts", "EMRVR", "SVR")
    labels = {"sbrl": "sbrl.RVM", "sbrl_starts": f"sbrl.RVM, n_init={N_INIT}", "EMRVR": "sklearn-rvm EMRVR",
              "SVR": "scikit-learn SVR"}
    rep.md()
    rep.md("| method | test MSE (mean ± s.e.) | #basis mean | fit time mean (s) | log evidence mean | notes |")
    rep.md("|:--|--:|--:|--:|--:|:--|")
    for name in methods:
        fits = [r[name] for r in rows if r[name] is not None]
        if not fits:  # SVR with --svr-draws 0
            continue
        ev = [f.evidence for f in fits]
        note = ""
        if name in ("sbrl", "sbrl_starts"):
            it = [f.extra["n_iter"] for f in fits]
            conv = [f.extra["converged"] for f in fits]
            note = (f"n_iter mean {np.mean(it):.1f} (max_iter {fits[0].extra['max_iter']}), "
                    f"converged_ {'n/a' if conv[0] is None else f'{sum(bool(c) for c in conv)}/{len(conv)}'}")
            if name == "sbrl_starts":
                note = f"best of {N_INIT} starts, not a default (its kept start's {note}); same γ"
        elif name == "EMRVR":
            note = "γ from the sbrl CV"
        else:
            note = f"γ, C, ε by GridSearchCV; the first {len(fits)} draws"
        rep.md(
            f"| {labels[name]} | {mean_se([f.mse for f in fits])} | {np.mean([f.n_basis for f in fits]):.1f} | "
            f"{np.mean([f.seconds for f in fits]):.3f} | {fmt(np.mean(ev)) if name != 'SVR' else '—'} | {note} |"
        )
    for mach, (err, nvec) in TIPPING_2001[problem.name].items():
        rep.md(f"| Tipping (2001) {mach} | {fmt(err)} | {nvec} | — | — | "
               f"published Table 2, 100 repetitions (unverified here) |")

    rep.md()
    rep.md("Per draw: #basis counts the bias when it is in the model (SVR: support vectors). "
           "L = independent log evidence on the raw-kernel design; `own` = sbrl's log_marginal_likelihood_; "
           f"`perturbed` = L of sbrl from {PERTURBED_STARTS} perturbed initial β's (min / median / max); "
           f"`guard` = L of sbrl with the reference's alignment test, max_cosine={REFERENCE_MAX_COSINE:g} "
           f"(the default, 1 − 1e-9, refuses only copies equal to rounding); `starts` = L of sbrl with "
           f"n_init={N_INIT}; `cos EMRVR` = the largest "
           f"cosine between two of EMRVR's kernel bases (`>`: above {REFERENCE_MAX_COSINE:g}).")
    rep.md()
    rep.md("| draw | γ | MSE sbrl | MSE EMRVR | MSE SVR | #b sbrl | #b EMRVR | #b SVR | L sbrl | L sbrl own | "
           "L EMRVR | L sbrl perturbed | L sbrl guard | L sbrl starts | cos EMRVR | sbrl n_iter / converged_ | "
           "SVR γ, C/std, ε/std |")
    rep.md("|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|:--|:--|")
    for k, r in enumerate(rows):
        s, e, v, o, Lp = r["sbrl"], r["EMRVR"], r["SVR"], r["sbrl_guard"], r["perturbed"]
        mse_svr, nb_svr, svr_params = "—", "—", "—"
        if v is not None:
            p = v.extra["params"]
            edge = f" (edge: {', '.join(v.extra['edge'])})" if v.extra["edge"] else ""
            mse_svr, nb_svr = fmt(v.mse), v.n_basis
            svr_params = f"{p['gamma']:.3g}, {p['C/std']:.3g}, {p['eps/std']:.3g}{edge}"
        c = e.extra["max_cosine"]
        rep.md(
            f"| {k} | {r['gamma']:.3g}{'*' if r['gamma_edge'] else ''} | {fmt(s.mse)} | {fmt(e.mse)} | "
            f"{mse_svr} | {s.n_basis} | {e.n_basis} | {nb_svr} | {s.evidence:.3f} | "
            f"{s.extra['own_L']:.3f} | {e.evidence:.3f} | {Lp.min():.2f} / {np.median(Lp):.2f} / {Lp.max():.2f} | "
            f"{o.evidence:.3f} | {r['sbrl_starts'].evidence:.3f} | {'>' if c > REFERENCE_MAX_COSINE else ''}{c:.5f} | "
            f"{s.extra['n_iter']} / {s.extra['converged']} | {svr_params} |"
        )
    if any(r["gamma_edge"] for r in rows):
        rep.md("\n`*`: γ at the edge of RVM_GAMMAS — widen the grid.")

    # Design checks (must be ~1e-12; EMRVR's μ check is at its convergence tolerance).
    worst = lambda key, m: max(float(r[m].extra[key]) for r in rows)  # noqa: E731
    rep.md()
    rep.md(
        f"Design checks (max over draws, relative to std(y)): sbrl prediction rebuilt from "
        f"[K(X, RVs), 1]·[coef_, intercept_]: {worst('recon', 'sbrl'):.1e}; EMRVR prediction rebuilt from "
        f"[K(X, X[relevance_]), 1]·[μ/s, μ₀]: {worst('recon', 'EMRVR'):.1e}; EMRVR Phi_ vs rebuilt [1, K/s] "
        f"(abs): {worst('Phi_diff', 'EMRVR'):.1e}; |s − EMRVR._scale|/s: {worst('scale_rel', 'EMRVR'):.1e}; "
        f"EMRVR fit from μ recomputed with its (α, β) vs its μ_: {worst('mu_fit_diff', 'EMRVR'):.1e}."
    )

    # Targets
    rep.md()
    ms, me = np.mean([r["sbrl"].mse for r in rows]), np.mean([r["EMRVR"].mse for r in rows])
    ok = [rep.check(ms <= MSE_FACTOR * me,
                    f"{problem.title}: sbrl MSE {fmt(ms)} ≤ {MSE_FACTOR} × EMRVR MSE {fmt(me)} "
                    f"(= {fmt(MSE_FACTOR * me)}; ratio {ms / me:.3f})")]
    Ls = np.array([r["sbrl"].evidence for r in rows])
    Le = np.array([r["EMRVR"].evidence for r in rows])
    wins, d, se = evidence_margin(Ls, Le)
    ok.append(rep.check(wins == len(rows),
                        f"{problem.title}: sbrl evidence ≥ EMRVR evidence on the same kernel in {wins}/{len(rows)} "
                        f"draws (mean L_sbrl − L_EMRVR = {d.mean():+.3f} ± {se:.2f} s.e.; min {d.min():+.3f})"))
    diagnose_evidence(rows, Ls, Le, rep)
    Lo = np.array([r["sbrl"].extra["own_L"] for r in rows])
    gap = float(np.max(np.abs(Lo - Ls) / np.maximum(1.0, np.abs(Ls))))
    ok.append(rep.check(gap <= EVIDENCE_REL_TOL,
                        f"{problem.title}: sbrl log_marginal_likelihood_ agrees with the independent log evidence "
                        f"(max relative difference {gap:.1e} ≤ {EVIDENCE_REL_TOL:g})"))
    return ok


# ----------------------------------------------------------------------------------------
# Speed section
# ----------------------------------------------------------------------------------------
def child_main(n: int, gamma: float, mode: str) -> None:
    """Run in a fresh subprocess: build Friedman #1 with n training points (standardised),
    fit sbrl's RVM if mode == "fit", and print one JSON line with the process's peak RSS."""
    X, y, _, _ = draw_data(PROBLEMS["friedman1"], 0, 1.0, n_train=n, n_test=0)
    out = {"mode": mode, "n": n, "rss_after_data_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}
    if mode == "fit":
        t0 = time.perf_counter()
        m = RVM(gamma=gamma, bias=True).fit(X, y)
        out["seconds"] = time.perf_counter() - t0
        out.update(n_rv=len(m.relevance_vectors_), bias=bool(np.isfinite(m.intercept_alpha_)), **sbrl_attributes(m))
        out["L"] = float(m.log_marginal_likelihood_)
    out["peak_rss_kib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps(out), flush=True)


def run_child(n: int, gamma: float, mode: str, env) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", str(n), repr(float(gamma)), mode]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"child {mode} failed ({proc.returncode}): {proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def speed_section(gamma: float, gamma_note: str, rep: Report, env) -> List[bool]:
    problem = PROBLEMS["friedman1"]
    rep.md()
    rep.md(f"## Speed (Friedman #1, γ = {gamma:.4g} {gamma_note})")
    rep.md()
    X, y, Xt, ft = draw_data(problem, 0, 1.0, n_train=SPEED_N)
    rep.progress(f"speed: sbrl at N={SPEED_N}, best of 3")
    times, s = [], None
    for _ in range(3):
        s = fit_sbrl(X, y, Xt, ft, gamma)
        times.append(s.seconds)
    t_s = min(times)
    rep.progress(f"speed: sbrl with n_init={N_INIT} at N={SPEED_N}, 1 fit")
    m = fit_sbrl(X, y, Xt, ft, gamma, n_init=N_INIT)
    rep.progress(f"speed: sbrl {t_s:.3f} s; EMRVR at N={SPEED_N} (1 fit with the BLAS threads as set, 1 with one)")
    e = fit_emrvr(X, y, Xt, ft, gamma)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        e1 = fit_emrvr(X, y, Xt, ft, gamma)
    # judged against EMRVR's faster run: multi-threaded BLAS is not always faster on 2 cores
    ratio = min(e.seconds, e1.seconds) / t_s
    conv = s.extra["converged"]
    conv_txt = ("converged_ n/a; n_iter_ < max_iter" if conv is None and s.extra["n_iter"] < s.extra["max_iter"]
                else f"converged_ {conv}")
    rep.md(f"N = {SPEED_N} training points, test MSE on {N_TEST} noise-free points:")
    rep.md()
    rep.md("| method | fit s | #basis | test MSE | log evidence | notes |")
    rep.md("|:--|--:|--:|--:|--:|:--|")
    rep.md(f"| sbrl.RVM | {t_s:.3f} (best of 3; all {', '.join(f'{t:.3f}' for t in times)}) | {s.n_basis} | "
           f"{fmt(s.mse)} | {s.evidence:.3f} | n_iter {s.extra['n_iter']} (max_iter {s.extra['max_iter']}), "
           f"{conv_txt} |")
    rep.md(f"| sbrl.RVM, n_init={N_INIT} | {m.seconds:.3f} (1 fit) | {m.n_basis} | {fmt(m.mse)} | {m.evidence:.3f} | "
           f"not a default, not a target; {min(e.seconds, e1.seconds) / m.seconds:.1f}× EMRVR's speed |")
    rep.md(f"| EMRVR | {e.seconds:.3f} (1 fit, BLAS threads as set) | {e.n_basis} | {fmt(e.mse)} | {e.evidence:.3f} | "
           f"tol {e.extra['tol']:g}, max_iter {e.extra['max_iter']} (iterations not exposed) |")
    rep.md(f"| EMRVR | {e1.seconds:.3f} (1 fit, one BLAS thread) | {e1.n_basis} | {fmt(e1.mse)} | {e1.evidence:.3f} | |")
    rep.md()
    ok = [rep.check(ratio >= SPEED_RATIO, f"N={SPEED_N}: EMRVR (faster of its two runs) / sbrl fit time = "
                                           f"{min(e.seconds, e1.seconds):.3f} / {t_s:.3f} s = "
                                           f"{ratio:.1f}× (target ≥ {SPEED_RATIO:g}×)")]
    if conv is False or (conv is None and s.extra["n_iter"] >= s.extra["max_iter"]):
        rep.md(f"  (sbrl stopped at max_iter = {s.extra['max_iter']}: this is not a converged fit time.)")

    rep.progress(f"speed: N={BIG_N} in fresh subprocesses (baseline, then fit)")
    base = run_child(BIG_N, gamma, "baseline", env)
    fit = run_child(BIG_N, gamma, "fit", env)
    mem_mib = (fit["peak_rss_kib"] - base["peak_rss_kib"]) / 1024.0
    rep.md()
    rep.md(f"N = {BIG_N}, sbrl.RVM in a fresh process: fit {fit['seconds']:.2f} s, {fit['n_rv']} RVs + "
           f"{'bias' if fit['bias'] else 'no bias'}, n_iter {fit['n_iter']} (max_iter {fit['max_iter']}), "
           f"converged_ {fit['converged']}, L = {fit['L']:.2f}. Peak RSS (ru_maxrss of the child itself): "
           f"{fit['peak_rss_kib'] / 1024:.0f} MiB for import + data + fit, {base['peak_rss_kib'] / 1024:.0f} MiB "
           f"for import + data only → the fit's peak memory {mem_mib:.0f} MiB.")
    rep.md()
    ok.append(rep.check(fit["seconds"] <= BIG_SECONDS,
                        f"N={BIG_N}: sbrl fit {fit['seconds']:.2f} s (target ≤ {BIG_SECONDS:g} s)"))
    ok.append(rep.check(mem_mib <= BIG_MEMORY_MIB,
                        f"N={BIG_N}: sbrl peak memory above baseline {mem_mib:.0f} MiB (target ≤ 1 GiB = 1024 MiB)"))
    if fit["converged"] is False or (fit["converged"] is None and fit["n_iter"] >= fit["max_iter"]):
        rep.md(f"  (sbrl stopped at max_iter = {fit['max_iter']} at N={BIG_N}: not a converged fit.)")
    return ok


# ----------------------------------------------------------------------------------------
# Main
# ----------------------------------------------------------------------------------------
def machine_info(rep: Report, args) -> None:
    import scipy
    import sklearn
    from threadpoolctl import threadpool_info

    try:
        from importlib.metadata import version

        rvm_version = version("sklearn-rvm")
    except Exception:  # pragma: no cover
        rvm_version = "?"
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    blas = sorted({(i["internal_api"], i["num_threads"]) for i in threadpool_info()})
    defaults = RVM()
    rep.md("# Friedman #1-#3: sbrl RVM vs EMRVR vs SVR (Tipping 2001, Table 2 protocol)")
    rep.md()
    rep.md(f"- machine: {platform.machine()} {platform.system()}, {os.cpu_count()} cores, load average "
           f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (1/5/15 min) at start; threads {blas}")
    rep.md(f"- python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
           f"scikit-learn {sklearn.__version__}, sklearn-rvm {rvm_version}")
    rep.md(f"- sbrl RVM defaults: max_iter={getattr(defaults, 'max_iter', '?')}, tol={getattr(defaults, 'tol', '?')}; "
           f"command: `{' '.join([Path(sys.argv[0]).name] + sys.argv[1:])}`")
    rep.md(f"- RVM γ grid {', '.join(f'{g:.3g}' for g in RVM_GAMMAS)}; "
           f"SVR grid γ {', '.join(f'{g:.3g}' for g in SVR_GAMMAS)} × C/std(y) {', '.join(f'{c:g}' for c in SVR_C_REL)}"
           f" × ε/std(y) {', '.join(f'{c:g}' for c in SVR_EPS_REL)} (5-fold CV on the training data)")
    rep.md(f"- Tipping (2001) Table 2 numbers are quoted, not verified here (the paper's table text was not "
           f"reachable); he used 100 repetitions, this run {args.draws} draws (SVR {min(args.svr_draws, args.draws)}).")


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "--child":  # internal: python bench_friedman.py --child N GAMMA MODE
        child_main(int(argv[1]), float(argv[2]), argv[3])
        return 0
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", nargs="+", choices=list(PROBLEMS), default=list(PROBLEMS))
    ap.add_argument("--draws", type=int, default=100, help="draws per problem (Tipping: 100 repetitions)")
    ap.add_argument("--svr-draws", type=int, default=10, help="SVR (a ~25 s grid search) on the first N draws")
    ap.add_argument("--sections", nargs="+", choices=["accuracy", "speed"], default=["accuracy", "speed"])
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "friedman.md")
    ap.add_argument("--blas-threads", type=int, default=None, help="cap BLAS/OpenMP threads (default: library default)")
    args = ap.parse_args(argv)

    env = dict(os.environ)
    limiter = None
    if args.blas_threads is not None:
        from threadpoolctl import threadpool_limits

        limiter = threadpool_limits(limits=args.blas_threads)
        for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
            env[var] = str(args.blas_threads)

    t_start = time.perf_counter()
    rep = Report()
    machine_info(rep, args)
    checks: List[bool] = []
    gamma0 = None
    if "accuracy" in args.sections:
        for name in args.problems:
            rows, ok = accuracy_problem(PROBLEMS[name], args.draws, args.svr_draws, rep)
            checks += ok
            if name == "friedman1":
                gamma0 = rows[0]["gamma"]
    if "speed" in args.sections:
        note = "chosen for draw 0 by the RVM CV"
        if gamma0 is None:
            rep.progress("speed: choosing γ for Friedman #1 draw 0 by the RVM CV")
            X, y, _, _ = draw_data(PROBLEMS["friedman1"], 0, 1.0)
            gamma0, _ = choose_gamma_rvm(X, y, KFold(N_FOLDS, shuffle=True, random_state=0))
        checks += speed_section(gamma0, note, rep, env)
    elapsed = time.perf_counter() - t_start
    rep.md()
    rep.md(f"**Summary: {sum(checks)}/{len(checks)} targets met; run time {elapsed:.0f} s.**")
    if args.out:
        rep.write(args.out)
        print(f"(written to {args.out})", flush=True)
    if limiter is not None:
        limiter.restore_original_limits()
    return 0


if __name__ == "__main__":
    sys.exit(main())
