"""The Friedman benchmark's own arithmetic (bench/bench_friedman.py): the independent log
evidence it judges both RVMs by, the cosine it diagnoses EMRVR's models with, and a smoke run
of the script (speed is measured by ``make bench``, never here)."""

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import multivariate_normal

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "bench"))
bench = pytest.importorskip("bench_friedman")


def test_log_evidence_is_the_gaussian_marginal():
    # L = log N(t | 0, β⁻¹I + Φ A⁻¹ Φᵀ), evaluated by scipy from the covariance itself
    rng = np.random.default_rng(0)
    Phi = rng.standard_normal((30, 4))
    alpha = np.array([0.5, 2.0, 10.0, 0.1])
    beta, t = 4.0, rng.standard_normal(30)
    C = np.eye(30) / beta + Phi @ np.diag(1.0 / alpha) @ Phi.T
    expected = multivariate_normal(mean=np.zeros(30), cov=C).logpdf(t)
    assert bench.log_evidence(Phi, t, alpha, beta) == pytest.approx(expected, rel=1e-12)


def test_log_evidence_of_the_empty_model_is_white_noise():
    t = np.array([0.3, -1.2, 2.0])
    beta = 2.5
    expected = 0.5 * (3 * np.log(beta / (2 * np.pi)) - beta * float(t @ t))
    assert bench.log_evidence(np.zeros((3, 0)), t, np.zeros(0), beta) == pytest.approx(expected, rel=1e-12)


def test_largest_cosine_of_known_columns():
    theta = 0.05
    K = np.array([[1.0, np.cos(theta), 0.0], [0.0, np.sin(theta), 1.0]]) * np.array([2.0, 3.0, 0.5])
    assert bench.largest_cosine(K) == pytest.approx(np.cos(theta), rel=1e-12)
    assert np.isnan(bench.largest_cosine(K[:, :1]))  # one basis: no pair


def test_smoke_run_writes_the_tables_the_targets_and_the_diagnosis(tmp_path):
    pytest.importorskip("sklearn_rvm")
    out = tmp_path / "friedman.md"
    assert bench.main(["--problems", "friedman2", "--draws", "2", "--svr-draws", "0",
                       "--sections", "accuracy", "--out", str(out)]) == 0
    text = out.read_text()
    rows = [line for line in text.splitlines() if line.startswith("| 0 |") or line.startswith("| 1 |")]
    assert len(rows) == 2 and all(line.count("|") == 18 for line in rows)  # 17 columns
    assert "scikit-learn SVR" not in text  # no SVR draws: no SVR row
    for line in ("sbrl MSE", "sbrl evidence ≥ EMRVR evidence", "sbrl log_marginal_likelihood_ agrees"):
        assert f"Friedman #2: {line}" in text
    assert "Diagnosis (not a target)" in text and "sbrl with that guard (max_cosine=0.999" in text
    assert "By the γ the CV chose" in text
    assert "sbrl with 5 starts (n_init=5, not the default)" in text and "| sbrl.RVM, n_init=5 |" in text
    assert "**Summary: " in text
