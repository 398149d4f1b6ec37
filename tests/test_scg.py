"""Tests of the scaled conjugate gradient optimiser (Møller 1993)."""

import numpy as np
import pytest

from sbrl.optim.scg import SCGResult, scg, scg_batch


def _quadratic(n, seed=0):
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    A = M @ M.T + n * np.eye(n)  # positive definite, moderate condition number
    x_star = rng.normal(size=n)
    b = A @ x_star
    return (lambda x: 0.5 * x @ A @ x - b @ x), (lambda x: A @ x - b), x_star


def _rosenbrock():
    f = lambda x: (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2
    g = lambda x: np.array([-2 * (1 - x[0]) - 400 * x[0] * (x[1] - x[0] ** 2),
                            200 * (x[1] - x[0] ** 2)])
    return f, g


@pytest.mark.parametrize("n", [2, 5, 20])
def test_quadratic_minimum_in_about_n_iterations(n):
    f, g, x_star = _quadratic(n, seed=n)
    # Conjugate directions reach a quadratic's minimum in ~n exact steps; SCG's
    # finite-difference curvature and β regularisation cost a few more.
    res = scg(f, g, np.zeros(n), max_iter=2 * n + 5)
    assert isinstance(res, SCGResult)
    np.testing.assert_allclose(res.x, x_star, atol=1e-6)
    assert res.f == pytest.approx(f(x_star), abs=1e-9)


def test_rosenbrock_minimum():
    f, g = _rosenbrock()
    res = scg(f, g, np.array([-1.2, 1.0]), max_iter=500, x_tol=1e-10, f_tol=1e-14)
    np.testing.assert_allclose(res.x, [1.0, 1.0], atol=1e-4)
    assert res.converged
    assert res.n_iter < 500


def test_f_never_increases_and_history_consistent():
    f, g = _rosenbrock()
    res = scg(f, g, np.array([-1.5, 2.0]), max_iter=200)
    h = np.asarray(res.history)
    assert len(h) == res.n_iter + 1
    assert h[0] == pytest.approx(f(np.array([-1.5, 2.0])))
    assert np.all(np.diff(h) <= 0.0)
    assert h[-1] == pytest.approx(res.f)
    assert res.f == pytest.approx(f(res.x))


def test_max_iter_respected_and_counts():
    f, g = _rosenbrock()
    res = scg(f, g, np.array([-1.2, 1.0]), max_iter=7)
    assert res.n_iter == 7
    assert not res.converged
    assert res.n_fev == 1 + 7  # one per iteration plus the initial one
    assert res.n_gev <= 1 + 2 * 7
    res0 = scg(f, g, np.array([-1.2, 1.0]), max_iter=0)
    assert res0.n_iter == 0 and np.array_equal(res0.x, [-1.2, 1.0])


def test_shape_preserved():
    f, g, x_star = _quadratic(6, seed=3)
    res = scg(lambda X: f(X.ravel()), lambda X: g(X.ravel()).reshape(2, 3),
              np.zeros((2, 3)), max_iter=50)
    assert res.x.shape == (2, 3)
    np.testing.assert_allclose(res.x.ravel(), x_star, atol=1e-6)


def test_starting_at_the_minimum_stops_immediately():
    f, g, x_star = _quadratic(4, seed=1)
    res = scg(f, g, x_star, max_iter=50)
    assert res.converged
    np.testing.assert_allclose(res.x, x_star, atol=1e-12)


@pytest.mark.parametrize("kw", [dict(max_iter=-1), dict(max_iter=2.5), dict(x_tol=-1.0),
                                dict(f_tol=-1e-3), dict(sigma0=0.0), dict(beta=-1.0)])
def test_bad_arguments_raise(kw):
    f, g = _rosenbrock()
    with pytest.raises(ValueError, match=next(iter(kw))):
        scg(f, g, np.zeros(2), **kw)


# ----- scg_batch: n problems in lockstep -------------------------------------------------------------
def _wavy_quadratics(n, d, seed=0):
    """n non-convex problems ½xᵀAᵢx − bᵢᵀx + Σ sin(3x): SCG meets rejected steps, restarts
    and every stopping rule on them."""
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, d, d))
    A = M @ M.transpose(0, 2, 1) + 0.1 * np.eye(d)
    b = rng.normal(size=(n, d))
    fi = lambda i, x: 0.5 * x @ A[i] @ x - b[i] @ x + np.sum(np.sin(3 * x))
    gi = lambda i, x: A[i] @ x - b[i] + 3 * np.cos(3 * x)
    return fi, gi, rng.normal(size=(n, d))


@pytest.mark.parametrize("max_iter", [0, 3, 20, 200])
def test_scg_batch_is_n_separate_scg_runs_bit_for_bit(max_iter):
    fi, gi, X0 = _wavy_quadratics(40, 5)
    calls = []

    def F(X, rows):
        calls.append(len(rows))
        return np.array([fi(i, x) for i, x in zip(rows, X)])

    G = lambda X, rows: np.array([gi(i, x) for i, x in zip(rows, X)])
    batch = scg_batch(F, G, X0, max_iter=max_iter)
    messages = set()
    for i in range(len(X0)):
        one = scg(lambda x: fi(i, x), lambda x: gi(i, x), X0[i], max_iter=max_iter)
        np.testing.assert_array_equal(batch.x[i], one.x)
        assert batch.f[i] == one.f
        assert (batch.n_iter[i], batch.n_fev[i], batch.n_gev[i]) == (one.n_iter, one.n_fev, one.n_gev)
        assert batch.converged[i] == one.converged and batch.message[i] == one.message
        np.testing.assert_array_equal(batch.history[i, : one.n_iter + 1], one.history)
        assert np.all(np.isnan(batch.history[i, one.n_iter + 1:]))
        messages.add(one.message)
    assert len(calls) <= 1 + max_iter  # one f call per lockstep iteration, over the active rows
    assert sorted(calls, reverse=True) == calls  # stopped problems are not evaluated again
    if max_iter == 200:
        assert messages == {"x_tol and f_tol satisfied", "search direction vanished"}


def test_scg_batch_needs_a_2d_start():
    f, g = _rosenbrock()
    with pytest.raises(ValueError, match="2-D"):
        scg_batch(lambda X, r: f(X), lambda X, r: g(X), np.zeros(2))


# ----- scg_compiled: one problem, compiled -------------------------------------------------------------
from numba import njit  # noqa: E402

from sbrl.optim.scg import BETA_INIT, SIGMA0, scg_compiled  # noqa: E402


@njit
def _wavy_f(x, p):
    A, b = p
    return 0.5 * np.dot(x, np.dot(A, x)) - np.dot(b, x) + np.sum(np.sin(3 * x))


@njit
def _wavy_g(x, p):
    A, b = p
    return np.dot(A, x) - b + 3 * np.cos(3 * x)


@pytest.mark.parametrize("max_iter", [0, 3, 20, 200])
def test_scg_compiled_follows_scg(max_iter):
    """The compiled loop is scg's iteration: the same end points, values and iteration counts
    to rounding on problems with rejected steps, restarts and every stopping rule."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        M = rng.normal(size=(4, 4))
        A, b, x0 = M @ M.T + 0.1 * np.eye(4), rng.normal(size=4), rng.normal(size=4)
        ref = scg(lambda x: _wavy_f(x, (A, b)), lambda x: _wavy_g(x, (A, b)), x0, max_iter=max_iter)
        x, fx, n_iter, converged = scg_compiled(_wavy_f, _wavy_g, x0, (A, b), max_iter, 1e-8, 1e-8, SIGMA0, BETA_INIT)
        np.testing.assert_allclose(x, ref.x, rtol=1e-7, atol=1e-9)
        assert fx == pytest.approx(ref.f, rel=1e-10, abs=1e-12)
        assert fx <= _wavy_f(x0, (A, b))
        if max_iter < 200:  # a short run: the same steps, so the same count
            assert (n_iter, converged) == (ref.n_iter, ref.converged)
