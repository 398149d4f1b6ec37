"""Tests of accurate online SVR (Ma, Theiler & Perkins 2003): KKT, batch equality, forgetting."""

import numpy as np
import pytest
from sklearn.svm import SVR

from sbrl.fa.svr import OnlineSVR
from sbrl.kernels import RBFKernel


def _data(n=200, seed=0, d=2):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-3, 3, size=(n, d))
    y = np.sin(X[:, 0]) * np.cos(X[:, 1]) + 0.1 * rng.normal(size=n)
    return X, y


def assert_kkt(model, C, eps, tol=1e-8):
    X, y, theta = model.X_, model.y_, model.coef_
    h = model.predict(X) - y  # margin function, recomputed from scratch
    S, E, R = model.margin_support_, model.error_support_, model.remaining_
    assert len(S) + len(E) + len(R) == len(y)
    assert abs(theta.sum()) < tol  # Σθ = 0
    # margin set: on the tube edge, 0 < |θ| < C, θ of the opposite sign to h
    np.testing.assert_allclose(np.abs(h[S]), eps, atol=tol)
    assert np.all(np.abs(theta[S]) <= C + tol)
    assert np.all(theta[S] * h[S] <= tol)
    # error set: |θ| = C and outside (or on) the tube on the side θ says
    np.testing.assert_allclose(np.abs(theta[E]), C, atol=tol)
    assert np.all(h[E][theta[E] > 0] <= -eps + tol)
    assert np.all(h[E][theta[E] < 0] >= eps - tol)
    # remaining set: θ = 0, inside the tube
    np.testing.assert_array_equal(theta[R], 0.0)
    assert np.all(np.abs(h[R]) <= eps + tol)
    # the maintained margins agree with the recomputed ones
    np.testing.assert_allclose(model.margins_, h, atol=1e-8)


@pytest.mark.parametrize("C, eps, gamma", [(5.0, 0.1, 0.5), (1.0, 0.05, 2.0), (50.0, 0.2, 0.3),
                                          (2.0, 0.0, 0.5)])
def test_incremental_training_satisfies_kkt_and_matches_batch_svr(C, eps, gamma):
    X, y = _data(seed=int(C))
    model = OnlineSVR(C=C, epsilon=eps, gamma=gamma)
    for xi, yi in zip(X, y):  # strictly one sample at a time
        model.partial_fit(xi, yi)
        if len(model.y_) in (1, 2, 10, 57):
            assert_kkt(model, C, eps)
    assert_kkt(model, C, eps)
    batch = SVR(kernel="rbf", C=C, epsilon=eps, gamma=gamma, tol=1e-10).fit(X, y)
    Xt = np.random.default_rng(9).uniform(-3, 3, size=(100, 2))
    np.testing.assert_allclose(model.predict(Xt), batch.predict(Xt), atol=1e-4)
    np.testing.assert_array_equal(model.support_, np.sort(batch.support_))
    assert model.n_support_ == len(batch.support_)
    # θ is less well determined than f (libsvm stops at its KKT tolerance): looser check
    np.testing.assert_allclose(model.dual_coef_, batch.dual_coef_.ravel()[
        np.argsort(batch.support_)], atol=1e-3)
    assert model.intercept_ == pytest.approx(float(batch.intercept_[0]), abs=1e-4)
    np.testing.assert_array_equal(model.support_vectors_, X[model.support_])


def test_solution_does_not_depend_on_the_order_of_samples():
    X, y = _data(n=120, seed=3)
    a = OnlineSVR(C=3.0, epsilon=0.1, gamma=1.0).fit(X, y)
    perm = np.random.default_rng(4).permutation(len(y))
    b = OnlineSVR(C=3.0, epsilon=0.1, gamma=1.0).fit(X[perm], y[perm])
    Xt = np.random.default_rng(5).uniform(-3, 3, size=(50, 2))
    np.testing.assert_allclose(a.predict(Xt), b.predict(Xt), atol=1e-9)
    np.testing.assert_array_equal(np.sort(perm[b.support_]), a.support_)


def test_forget_equals_training_without_the_sample():
    C, eps, gamma = 2.0, 0.05, 0.8
    X, y = _data(n=150, seed=1)
    full = OnlineSVR(C=C, epsilon=eps, gamma=gamma).fit(X, y)
    Xt = np.random.default_rng(2).uniform(-3, 3, size=(60, 2))
    # one sample from each set: margin SV, error SV, remaining
    picks = [full.margin_support_[0], full.error_support_[0], full.remaining_[0]]
    for k in picks:
        model = OnlineSVR(C=C, epsilon=eps, gamma=gamma).fit(X, y)
        model.forget(k)
        ref = OnlineSVR(C=C, epsilon=eps, gamma=gamma).fit(np.delete(X, k, 0),
                                                            np.delete(y, k))
        np.testing.assert_allclose(model.predict(Xt), ref.predict(Xt), atol=1e-9)
        np.testing.assert_array_equal(model.support_, ref.support_)
        np.testing.assert_allclose(model.coef_, ref.coef_, atol=1e-8)
        assert_kkt(model, C, eps)


def test_sliding_window_by_forgetting_the_oldest():
    C, eps, gamma = 4.0, 0.1, 1.0
    X, y = _data(n=160, seed=6)
    model = OnlineSVR(C=C, epsilon=eps, gamma=gamma)
    for i in range(len(y)):
        model.partial_fit(X[i], y[i])
        if len(model.y_) > 60:
            model.forget(0)
    assert len(model.y_) == 60
    assert_kkt(model, C, eps)
    batch = SVR(C=C, epsilon=eps, gamma=gamma, tol=1e-10).fit(X[-60:], y[-60:])
    np.testing.assert_allclose(model.predict(X), batch.predict(X), atol=1e-4)
    np.testing.assert_array_equal(model.X_, X[-60:])


def test_duplicate_inputs():
    rng = np.random.default_rng(3)
    X = rng.integers(0, 6, size=(150, 2)).astype(float)  # only 36 distinct inputs
    y = np.sin(X[:, 0]) + 0.3 * rng.normal(size=150)
    model = OnlineSVR(C=5.0, epsilon=0.1, gamma=0.5).fit(X, y)
    assert_kkt(model, 5.0, 0.1)
    batch = SVR(C=5.0, epsilon=0.1, gamma=0.5, tol=1e-10).fit(X, y)
    np.testing.assert_allclose(model.predict(X), batch.predict(X), atol=1e-4)


def test_bounds_normalisation_and_custom_kernel():
    X, y = _data(n=80, seed=7)
    lower, upper = np.array([-3.0, -3.0]), np.array([3.0, 3.0])
    # x̃ = x / σ with σ = 6/√12 on these bounds (sbrl.kernels), so γ on x̃ equals 12γ/36 on x
    a = OnlineSVR(C=2.0, epsilon=0.1, gamma=1.5, bounds=(lower, upper)).fit(X, y)
    np.testing.assert_allclose(a._k(lower[None], upper[None]), np.exp(-1.5 * 2 * 12))
    b = OnlineSVR(C=2.0, epsilon=0.1, gamma=0.5).fit(X, y)
    np.testing.assert_allclose(a.predict(X), b.predict(X), atol=1e-9)
    lin = OnlineSVR(C=2.0, epsilon=0.1, kernel=lambda A, B: A @ B.T).fit(X, y)
    batch = SVR(kernel="linear", C=2.0, epsilon=0.1, tol=1e-10).fit(X, y)
    np.testing.assert_allclose(lin.predict(X), batch.predict(X), atol=1e-4)


def test_small_cases():
    model = OnlineSVR(C=1.0, epsilon=0.1, gamma=1.0)
    np.testing.assert_array_equal(model.predict(np.zeros((2, 1))), 0.0)
    model.partial_fit([0.0], 1.0)
    assert abs(model.predict([[0.0]])[0] - 1.0) <= 0.1 + 1e-12
    model.partial_fit(np.array([[1.0], [2.0]]), np.array([0.0, -1.0]))  # a batch
    assert len(model.y_) == 3
    assert_kkt(model, 1.0, 0.1)
    model.forget(-1)
    assert len(model.y_) == 2
    with pytest.raises(IndexError):
        model.forget(5)


@pytest.mark.parametrize("kw, name", [
    (dict(C=0.0), "C"), (dict(epsilon=-0.1), "epsilon"), (dict(gamma=0.0), "gamma"),
    (dict(kernel=3), "kernel"), (dict(bounds=([0.0], [0.0])), "bounds"),
    (dict(max_steps=0), "max_steps"),
])
def test_bad_hyperparameters_raise(kw, name):
    with pytest.raises(ValueError, match=name):
        OnlineSVR(**kw).partial_fit([0.0], 0.0)


def test_save_load_roundtrip_and_continue(tmp_path):
    X, y = _data(n=120, seed=11)
    a = OnlineSVR(C=3.0, epsilon=0.1, gamma=1.0, bounds=([-3, -3], [3, 3]))
    a.fit(X[:100], y[:100])
    a.save_npz(tmp_path / "svr.npz")
    b = OnlineSVR.load_npz(tmp_path / "svr.npz")
    np.testing.assert_array_equal(a.predict(X), b.predict(X))
    np.testing.assert_array_equal(a.support_, b.support_)
    for m in (a, b):  # both keep learning and forgetting identically
        m.partial_fit(X[100:], y[100:])
        m.forget(3)
    np.testing.assert_allclose(a.predict(X), b.predict(X), atol=1e-9)
    assert_kkt(b, 3.0, 0.1)


def test_sklearn_clone():
    from sklearn.base import clone

    a = OnlineSVR(C=2.0, epsilon=0.05, gamma=0.7).fit(*_data(n=30))
    twin = clone(a)
    assert twin.get_params() == a.get_params() and twin.n_samples_ == 0


def _next_event_vectorised(c, unlearn, q, target_c, C, eps, theta, h, dh, sets, side, S, rate, n):
    """The bookkeeping step's event as the vectorised formulas find it (the implementation
    before the compiled :func:`sbrl.fa.svr._next_event`): the oracle it must match."""
    from sbrl.fa import svr as m

    cand = []
    offer = lambda L, kind, idx: cand.append((max(float(L), 0.0), kind, idx))
    if unlearn:
        if len(S):
            offer(abs(theta[c]), m.C_DONE, c)
    elif len(S):
        if dh[c] * (target_c - h[c]) > 0:
            offer((target_c - h[c]) / dh[c], m.C_S, c)
        offer(C - q * theta[c], m.C_E, c)
    else:
        offer((target_c - h[c]) / dh[c], m.C_R, c)
    if len(S):
        th, plus = theta[S], side[S] > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            L_up = np.where(rate > m._TINY, (np.where(plus, C, 0.0) - th) / rate, np.inf)
            L_dn = np.where(rate < -m._TINY, (np.where(plus, 0.0, -C) - th) / rate, np.inf)
        for L_all, to_E in ((L_up, plus), (L_dn, ~plus)):
            j = int(np.argmin(L_all))
            if np.isfinite(L_all[j]):
                offer(L_all[j], m.S_E if to_E[j] else m.S_R, int(S[j]))
    idx = np.arange(n)
    other = (sets[:n] == m._E) | (sets[:n] == m._R)
    other[c] = False
    E, R = other & (sets[:n] == m._E), other & (sets[:n] == m._R)
    groups = ((E & (theta[:n] > 0) & (dh > m._TINY), m.TO_LOWER), (E & (theta[:n] < 0) & (dh < -m._TINY), m.TO_UPPER),
              (R & (dh > m._TINY), m.TO_UPPER), (R & (dh < -m._TINY), m.TO_LOWER))
    for mask, kind in groups:
        ii = idx[mask]
        if ii.size:
            L = ((eps if kind == m.TO_UPPER else -eps) - h[ii]) / dh[ii]
            j = int(np.argmin(L))
            offer(L[j], kind, int(ii[j]))
    if not cand:
        return None
    w = int(np.argmin([L for L, _, _ in cand]))
    return cand[w]


@pytest.mark.parametrize("seed", range(40))
def test_compiled_event_search_matches_the_vectorised_formulas(seed):
    """Bit for bit the same step length, event and sample, ties included (coarse values
    make ties between samples and between events frequent)."""
    from sbrl.fa.svr import _next_event

    rng = np.random.default_rng(seed)
    n, C, eps = int(rng.integers(2, 30)), 1.0, 0.1
    coarse = lambda size: rng.integers(-4, 5, size=size) / 4.0
    sets = rng.integers(0, 3, size=n).astype(np.int8)
    c = int(rng.integers(n))
    sets[c] = -1
    S = np.flatnonzero(sets == 1) if seed % 5 else np.zeros(0, dtype=np.int64)
    sets[sets == 1] = 0 if not S.size else 1
    theta, h, dh = coarse(n) * C, coarse(n) * eps * 3, coarse(n)
    dh[c] = dh[c] or 0.5
    side = rng.choice(np.array([-1, 1], dtype=np.int8), size=n)
    rate = coarse(S.size)
    q = float(rng.choice([-1.0, 1.0]))
    for unlearn in (False, True):
        got = _next_event(c, unlearn, q, -q * eps, C, eps, theta, h, dh, sets, side, S, rate, n)
        want = _next_event_vectorised(c, unlearn, q, -q * eps, C, eps, theta, h, dh, sets, side, S, rate, n)
        if want is None:  # no admissible step
            assert got[1] < 0
        else:
            assert (float(got[0]), int(got[1]), int(got[2])) == want


def test_kernel_cache_follows_reassigned_parameters():
    X, y = _data(60)
    model = OnlineSVR(C=5.0, epsilon=0.1, gamma=0.5).fit(X, y)
    before = model.predict(X[:5])
    np.testing.assert_array_equal(model.kernel_to_samples(X[3]), RBFKernel(gamma=0.5)(model.X_, X[3:4])[:, 0])
    model.set_params(gamma=2.0)  # a new γ: the kernel is rebuilt (the model is no longer trained for it)
    np.testing.assert_array_equal(model.kernel_to_samples(X[3]), RBFKernel(gamma=2.0)(model.X_, X[3:4])[:, 0])
    assert not np.array_equal(model.predict(X[:5]), before)


def test_near_duplicate_inputs_in_a_sliding_window_keep_the_kkt_conditions():
    """Inputs 1e-4 apart (a mountain-car state at the wall, repeated) move together: the new
    sample's θ can reach its bound C in the very step in which a margin SV reaches its own,
    a tie the step's event does not cover. The sample is then an error SV (its θ was once
    dropped, breaking Σθ = 0, and later steps met a singular Q_SS)."""
    rng = np.random.default_rng(3)
    base = rng.integers(0, 4, size=(40, 2)).astype(float)
    X = np.repeat(base, 3, axis=0) + rng.normal(scale=1e-4, size=(120, 2))
    y = np.sin(X[:, 0]) + 0.5 * rng.normal(size=120)
    model = OnlineSVR(C=10.0, epsilon=0.05, gamma=1.0)
    for i, (xi, yi) in enumerate(zip(X, y)):
        model.partial_fit(xi, yi)
        if len(model.y_) > 30:
            model.forget(0)
        assert abs(model.coef_.sum()) < 1e-8, i
    assert_kkt(model, 10.0, 0.05, tol=1e-6)
    batch = SVR(C=10.0, epsilon=0.05, gamma=1.0, tol=1e-10).fit(model.X_, model.y_)
    np.testing.assert_allclose(model.predict(model.X_), batch.predict(model.X_), atol=1e-4)
    # R, kept by rank-one updates (and recomputed from Q_SS where its κ came out <= 0), is
    # the inverse of [[0, 1'], [1, Q_SS]]
    S = list(model._Sidx)
    np.testing.assert_allclose(model._Rm @ model._bordered(S), np.eye(len(S) + 1), atol=1e-6)

