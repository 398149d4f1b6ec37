"""Benchmark: sbrl's fast sequential RVM against EM-based RVM and ARD regression.

    python bench/bench_rvm.py [--sizes 100 300 1000 3000] [--budget 120] [--seed 0]

Data: Tipping's sinc, sin(x)/x, at N equally spaced inputs on [-10, 10] with N(0, 0.1²)
noise; the test RMS is measured against the noise-free curve on 1000 grid points.

Same kernel design for every method: the Gaussian kernel k(x, x') = exp(-γ‖x − x'‖²) on the
raw inputs with γ = 0.1 (no normalisation, no factor ½ — the convention of scikit-learn's
``rbf_kernel`` and of sklearn-rvm's ``EMRVR(gamma=...)``), every training input a candidate
basis, plus a bias:

- ``sbrl.RVM``  — ``RVM(gamma=0.1, bias=True)``, defaults max_iter=100, tol=1e-5 (best of 3).
- ``EMRVR``     — sklearn-rvm's EM RVM, ``EMRVR(kernel="rbf", gamma=0.1)`` (bias_used=True
  by default; its own defaults tol=1e-3, max_iter=5000).
- ``ARDRegression`` — scikit-learn's ARD on the N × N kernel design K(X, X) with
  fit_intercept=True (its defaults); O(N³) per iteration, so only N ≤ 300.

Above N = 1000 a method is skipped when its fit time extrapolated from the previous size as
O(N³) exceeds ``--budget`` seconds (EMRVR at N = 3000 takes about 4 minutes on 2 cores);
the output says so. #RV counts the kernel bases kept
(sbrl: relevance_vectors_; EMRVR: relevance_ minus the bias; ARD: weights with
λ < threshold_lambda).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from sbrl.fa import RVM  # noqa: E402
from sbrl.kernels import RBFKernel  # noqa: E402

GAMMA = 0.1
NOISE = 0.1
#: Every method runs at N <= this (the N = 1000 comparison is the target); above it a fit
#: is skipped when its time extrapolated as O(N^3) exceeds --budget.
ALWAYS_UP_TO = 1000


def sinc(x):
    return np.sinc(np.asarray(x) / np.pi)


def data(n, seed):
    rng = np.random.default_rng(seed)
    x = np.linspace(-10.0, 10.0, n)[:, None]
    return x, sinc(x[:, 0]) + NOISE * rng.standard_normal(n)


def fit_sbrl(X, y, Xt):
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        m = RVM(gamma=GAMMA, bias=True).fit(X, y)
        best = min(best, time.perf_counter() - t0)
    return best, m.predict(Xt), len(m.relevance_vectors_), f"L={m.log_marginal_likelihood_:.1f}, {m.n_iter_} it"


def fit_emrvr(X, y, Xt):
    from sklearn_rvm import EMRVR

    m = EMRVR(kernel="rbf", gamma=GAMMA)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m.fit(X, y)  # EMRVR.fit returns None
    dt = time.perf_counter() - t0
    n_rv = len(m.relevance_) - int(m.bias_used)
    return dt, m.predict(Xt), n_rv, ""


def fit_ard(X, y, Xt):
    from sklearn.linear_model import ARDRegression

    kern = RBFKernel(gamma=GAMMA)
    m = ARDRegression()
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m.fit(kern(X, X), y)
    dt = time.perf_counter() - t0
    n_rv = int(np.sum(m.lambda_ < m.threshold_lambda))
    return dt, m.predict(kern(Xt, X)), n_rv, f"{m.n_iter_} it" if hasattr(m, "n_iter_") else ""


METHODS = [("sbrl.RVM", fit_sbrl, None), ("EMRVR", fit_emrvr, None), ("ARDRegression", fit_ard, 300)]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 300, 1000, 3000])
    ap.add_argument("--budget", type=float, default=120.0, help="skip a fit predicted to take longer (s)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    try:
        import sklearn_rvm  # noqa: F401
    except ImportError:
        print("sklearn-rvm is not installed (pip install -e .[bench]); EMRVR is skipped.")
        METHODS[:] = [m for m in METHODS if m[0] != "EMRVR"]

    import scipy
    import sklearn

    print(f"# sbrl RVM benchmark — sinc, noise {NOISE}, RBF gamma={GAMMA} on raw x (exp(-gamma*|x-x'|^2)), bias")
    print(
        f"# python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"scikit-learn {sklearn.__version__}, {os.cpu_count()} CPUs, seed {args.seed}, budget {args.budget:g} s"
    )
    Xt = np.linspace(-10.0, 10.0, 1000)[:, None]
    ft = sinc(Xt[:, 0])
    last = {}  # method -> (N, seconds)
    rows = []
    notes = []
    print()
    print("|     N | method        |   fit s | EMRVR s / s |  test RMS | #RV | notes")
    print("|------:|:--------------|--------:|------------:|----------:|----:|:------")
    for n in args.sizes:
        X, y = data(n, args.seed)
        res = {}
        for name, fn, n_max in METHODS:
            if n_max is not None and n > n_max:
                notes.append(f"{name} skipped at N={n}: only run for N <= {n_max} (O(N^3) per iteration).")
                continue
            if name in last and n > ALWAYS_UP_TO:
                n0, t0 = last[name]
                pred = t0 * (n / n0) ** 3
                if pred > args.budget:
                    notes.append(
                        f"{name} skipped at N={n}: predicted {pred:.0f} s from {t0:.1f} s at N={n0} (O(N^3)) "
                        f"> budget {args.budget:g} s (raise --budget to run it)."
                    )
                    continue
            dt, pred_t, n_rv, extra = fn(X, y, Xt)
            last[name] = (n, dt)
            rms = float(np.sqrt(np.mean((pred_t - ft) ** 2)))
            res[name] = (dt, rms, n_rv)
            rows.append((n, name, dt, rms, n_rv, extra))
        for name in res:
            dt, rms, n_rv = res[name]
            ratio = f"{res['EMRVR'][0] / dt:11.1f}" if "EMRVR" in res else " " * 11
            extra = next(r[5] for r in rows if r[0] == n and r[1] == name)
            print(f"| {n:5d} | {name:13s} | {dt:7.3f} | {ratio} | {rms:9.4f} | {n_rv:3d} | {extra}")
        if n == 1000 and "EMRVR" in res and "sbrl.RVM" in res:
            (ts, rs, ks), (te, re_, ke) = res["sbrl.RVM"], res["EMRVR"]
            ok = te / ts >= 50 and rs <= 1.05 * re_ and ks <= ke + 3
            notes.append(
                f"target at N=1000 ({'MET' if ok else 'NOT MET'}): speed-up {te / ts:.0f}x (>= 50x), "
                f"RMS {rs:.4f} vs {re_:.4f} (within 5%: {rs <= 1.05 * re_}), RVs {ks} vs {ke} (<= +3: {ks <= ke + 3})."
            )
    print()
    for line in notes:
        print("- " + line)


if __name__ == "__main__":
    main()
