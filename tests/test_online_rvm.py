"""sbrl.fa.OnlineRVM (oRVM, boRVM) and MultiOutputRVM (moRVM): section 3.1."""

import numpy as np
import pytest
from sklearn.base import clone

from sbrl.fa import RVM, MultiOutputRVM, OnlineRVM, load_npz
from sbrl.kernels import RBFKernel

from numerics import EXP_ULP, assert_sum_close, assert_ulp, nudged

GAMMA = 0.1
X_TEST = np.linspace(-10, 10, 500)[:, None]
SINC = np.sinc(X_TEST[:, 0] / np.pi)
COS = np.cos(X_TEST[:, 0]) * np.exp(-X_TEST[:, 0] ** 2 / 50)


def sorted_sinc(seed=0, n=100):
    """fig-3.1's data: Tipping's sinc fed left to right."""
    rng = np.random.default_rng(seed)
    x = np.linspace(-10, 10, n)[:, None]
    return x, np.sinc(x[:, 0] / np.pi) + 0.1 * rng.standard_normal(n)


def rms(pred, truth=SINC):
    return float(np.sqrt(np.mean((pred - truth) ** 2)))


def stream(model, X, y):
    for i in range(len(X)):
        model.partial_fit(X[i : i + 1], y[i : i + 1])
    return model


def test_buffer_makes_the_sorted_sinc_fit_more_accurate():
    """C-3.1-buffer-accuracy: boRVM (l = 25) ends more accurate than oRVM (l = 0)."""
    e0, e25 = [], []
    for seed in range(3):
        X, y = sorted_sinc(seed)
        e0.append(rms(stream(OnlineRVM(buffer_size=0, gamma=GAMMA), X, y).predict(X_TEST)))
        e25.append(rms(stream(OnlineRVM(buffer_size=25, gamma=GAMMA), X, y).predict(X_TEST)))
    assert all(b < a for a, b in zip(e0, e25)), (e0, e25)
    assert np.mean(e25) < 0.1


def test_memory_stays_bounded_while_10000_samples_stream_in():
    rng = np.random.default_rng(0)
    n, l = 10_000, 10
    X = rng.uniform(-10, 10, size=(n, 1))
    y = np.sinc(X[:, 0] / np.pi) + 0.1 * rng.standard_normal(n)
    # a loose tol keeps the test fast; memory does not depend on it
    m = OnlineRVM(buffer_size=l, gamma=GAMMA, tol=1e-2, max_iter=10)
    largest = 0
    for i in range(n):
        m.partial_fit(X[i : i + 1], y[i : i + 1])
        n_rv, n_stored = len(m.relevance_vectors_), len(m.stored_X_)
        assert m.gram_.shape == (n_stored, n_stored)
        assert n_stored <= n_rv + l and len(m.buffer_) <= l
        largest = max(largest, n_stored)
    assert m.n_samples_seen_ == n
    assert largest <= 40  # RVs + buffer, never the 10,000 samples
    np.testing.assert_allclose(m.gram_, RBFKernel(GAMMA)(m.stored_X_), rtol=1e-12)
    assert rms(m.predict(X_TEST)) < 0.15
    assert 0.07 < m.beta_ ** -0.5 < 0.13  # β from every sample seen: close to the noise 0.1


def test_orvm_keeps_only_relevance_vectors():
    X, y = sorted_sinc(1)
    m = OnlineRVM(gamma=GAMMA)
    for i in range(len(X)):
        m.partial_fit(X[i : i + 1], y[i : i + 1])
        assert len(m.buffer_) == 0
        np.testing.assert_array_equal(m.stored_X_, m.relevance_vectors_)
        assert np.all(np.isfinite(m.stored_alpha_))
    assert 0 < len(m.relevance_vectors_) < 20


def test_incremental_and_decremental_steps_keep_the_gram_matrix_exact():
    X, y = sorted_sinc(2)
    m = OnlineRVM(buffer_size=5, gamma=GAMMA)
    for i in range(len(X)):
        m.partial_fit(X[i : i + 1], y[i : i + 1])
        np.testing.assert_allclose(m.gram_, RBFKernel(GAMMA)(m.stored_X_), rtol=1e-12)
        rv = np.isfinite(m.stored_alpha_)
        np.testing.assert_array_equal(m.stored_X_[rv], m.relevance_vectors_)
        np.testing.assert_array_equal(m.stored_X_[~rv], m.buffer_)


def test_full_buffer_drops_the_candidate_closest_to_the_rvs():
    """Section 3.1.1: when the buffer is over-full, the candidates with the largest kernel
    value to their nearest RV go first."""
    m = OnlineRVM(buffer_size=2, gamma=1.0)
    m.gram_ = RBFKernel(1.0)(np.array([[0.0], [0.1], [3.0], [1.0], [5.0], [0.5]]))
    rv = np.array([True, False, False, False, True, False])  # RVs at 0 and 5
    keep = m._select_buffer(rv)
    # candidates 0.1, 3.0, 1.0, 0.5: nearest-RV kernel values e^-0.01, e^-4, e^-1, e^-0.25
    assert keep.tolist() == [True, False, True, True, True, False]
    m.buffer_size = 0
    assert m._select_buffer(rv).tolist() == rv.tolist()


def test_empty_model_predicts_the_prior():
    m = OnlineRVM(beta_init=4.0)
    mean, std = m.predict(np.zeros((3, 2)), return_std=True)
    np.testing.assert_array_equal(mean, 0.0)
    np.testing.assert_allclose(std, 0.5)
    np.testing.assert_array_equal(m.predict_gradient(np.ones((2, 2))), 0.0)
    assert OnlineRVM().predict(np.zeros((1, 1)), return_std=True)[1][0] == 1.0
    with pytest.raises(ValueError, match="features"):
        OnlineRVM(bounds=([0.0, 0.0], [1.0, 1.0])).predict(np.zeros((1, 3)))


def test_refresh_targets_replaces_stored_targets_by_predictions():
    """Algorithm 1: t_RV = Q(X_RV) before each update."""
    X, y = sorted_sinc(3, n=40)
    m = stream(OnlineRVM(buffer_size=5, gamma=GAMMA), X[:30], y[:30])
    before_X, before_pred = m.stored_X_.copy(), m.predict(m.stored_X_)
    m.partial_fit(X[30:31], y[30:31] + 5.0, refresh_targets=True)
    for x, p in zip(before_X, before_pred):
        hit = np.flatnonzero(np.all(m.stored_X_ == x, axis=1))
        if hit.size:
            assert m.stored_t_[hit[0]] == pytest.approx(p, rel=1e-12)
    unrefreshed = stream(OnlineRVM(buffer_size=5, gamma=GAMMA), X[:30], y[:30])
    unrefreshed.partial_fit(X[30:31], y[30:31] + 5.0)
    assert not np.allclose(m.predict(X_TEST), unrefreshed.predict(X_TEST))


def test_fit_is_reset_then_stream():
    X, y = sorted_sinc(4)
    a = OnlineRVM(buffer_size=3, gamma=GAMMA).fit(X, y)
    b = stream(OnlineRVM(buffer_size=3, gamma=GAMMA), X, y)
    c = a.fit(X, y)  # refitting forgets the first stream
    for other in (b, c):
        np.testing.assert_array_equal(a.predict(X_TEST), other.predict(X_TEST))
        assert other.n_samples_seen_ == len(X)
    np.testing.assert_array_equal(a.partial_fit(X[:5], y[:5]).n_samples_seen_, len(X) + 5)


def test_snapshot_mid_stream_resumes_identically(tmp_path):
    X, y = sorted_sinc(5)
    m = stream(OnlineRVM(buffer_size=4, gamma=GAMMA, bias=True), X[:60], y[:60])
    m.save_npz(tmp_path / "o.npz")
    back = load_npz(tmp_path / "o.npz")
    assert isinstance(back, OnlineRVM) and back.n_samples_seen_ == 60
    stream(m, X[60:], y[60:])
    stream(back, X[60:], y[60:])
    np.testing.assert_array_equal(m.predict(X_TEST, return_std=True)[1], back.predict(X_TEST, return_std=True)[1])
    empty = OnlineRVM()
    empty.save_npz(tmp_path / "e.npz")
    assert load_npz(tmp_path / "e.npz").predict(np.zeros((1, 1)))[0] == 0.0


@pytest.mark.parametrize("memory", [None, 5.0, 0])
def test_beta_memory_discounts_the_forgotten_residuals(memory):
    """n_f ← λ n_f + n_gone and RSS_f ← λ RSS_f + RSS_gone per sample (λ = 1 − 1/m; None: 1;
    0: nothing pooled), where the forgotten samples' residuals are those under the model
    fitted with them."""
    lam = {None: 1.0, 5.0: 0.8, 0: 0.0}[memory]
    X, y = sorted_sinc(6, n=60)
    m = OnlineRVM(buffer_size=2, gamma=GAMMA, beta_memory=memory)
    n_f = rss_f = 0.0
    pooled = 0
    for i in range(len(X)):
        before_X = np.vstack([m.stored_X_, X[i : i + 1]]) if i else X[:1]
        before_t = np.append(m.stored_t_, y[i]) if i else y[:1]
        m.partial_fit(X[i : i + 1], y[i : i + 1])
        gone = np.array([not np.any(np.all(m.stored_X_ == x, axis=1)) for x in before_X])
        r = before_t[gone] - m.predict(before_X[gone]) if gone.any() else np.zeros(0)
        n_f = lam * n_f + (gone.sum() if lam else 0)
        rss_f = lam * rss_f + (float(r @ r) if lam else 0.0)
        pooled += int(gone.sum())
        assert m.forgotten_n_ == pytest.approx(n_f, rel=1e-12, abs=1e-12)
        assert m.forgotten_rss_ == pytest.approx(rss_f, rel=1e-8, abs=1e-12)
    assert pooled > 20  # the stream did forget samples


def test_online_validation():
    m = stream(OnlineRVM(gamma=GAMMA), *sorted_sinc(n=10))
    with pytest.raises(ValueError, match="X has 2 features, but OnlineRVM is expecting 1"):
        m.partial_fit(np.zeros((1, 2)), np.zeros(1))
    with pytest.raises(ValueError, match="Input y contains NaN"):
        m.partial_fit(np.zeros((1, 1)), np.array([np.nan]))
    with pytest.raises(ValueError, match="buffer_size"):
        OnlineRVM(buffer_size=-1).partial_fit(np.zeros((1, 1)), np.zeros(1))
    for bad in (0.5, -1, float("inf"), "x", True):
        with pytest.raises(ValueError, match="beta_memory"):
            OnlineRVM(beta_memory=bad).partial_fit(np.zeros((1, 1)), np.zeros(1))
    assert clone(m).get_params() == m.get_params()


# ---------------------------------------------------------------------------------------
# MultiOutputRVM (moRVM, section 3.1.2)
# ---------------------------------------------------------------------------------------
def two_curves(seed=0, n=100):
    rng = np.random.default_rng(seed)
    x = np.linspace(-10, 10, n)[:, None]
    clean = np.column_stack([np.sinc(x[:, 0] / np.pi), np.cos(x[:, 0]) * np.exp(-x[:, 0] ** 2 / 50)])
    return x, clean + 0.1 * rng.standard_normal(clean.shape)


def test_batch_fit_shares_beta_at_its_fixed_point():
    """β_shared = (K·N − Σγ) / Σ_k ‖t_k − Φμ_k‖² at convergence (eq. 2.14 pooled)."""
    X, Y = two_curves()
    m = MultiOutputRVM(gamma=GAMMA, max_iter=1000).fit(X, Y)
    assert m.beta_[0] == m.beta_[1]
    g = rss = 0.0
    for k, est in enumerate(m.estimators_):
        Phi = RBFKernel(GAMMA)(X, est.relevance_vectors_)
        g += np.sum(1 - est.alpha_ * np.diag(est.sigma_))
        rss += np.sum((Y[:, k] - Phi @ est.coef_) ** 2)
    assert m.beta_[0] == pytest.approx((2 * len(X) - g) / rss, rel=1e-4)
    mean, std = m.predict(X_TEST, return_std=True)
    assert mean.shape == std.shape == (500, 2)
    assert rms(mean[:, 0]) < 0.06 and rms(mean[:, 1], COS) < 0.06
    assert m.n_relevance_vectors_ == sum(len(rv) for rv in m.relevance_vectors_)


def test_one_output_is_the_rvm():
    X, Y = two_curves(1)
    m = MultiOutputRVM(gamma=GAMMA, bias=True).fit(X, Y[:, :1])
    r = RVM(gamma=GAMMA, bias=True).fit(X, Y[:, 0])
    np.testing.assert_allclose(m.predict(X_TEST)[:, 0], r.predict(X_TEST), rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(m.relevance_vectors_[0], r.relevance_vectors_)
    one = MultiOutputRVM(gamma=GAMMA, bias=True).fit(X, Y[:, 0])  # a 1-D y is one output, predicted 1-D
    np.testing.assert_allclose(one.predict(X_TEST), r.predict(X_TEST), rtol=1e-10, atol=1e-12)


def test_online_two_outputs_share_beta():
    """fig-3.1c: a 2-D output streamed one sample at a time with β_shared."""
    X, Y = two_curves(2)
    m = MultiOutputRVM(buffer_size=25, gamma=GAMMA)
    for i in range(len(X)):
        m.partial_fit(X[i : i + 1], Y[i : i + 1])
        assert m.beta_[0] == m.beta_[1]
    pred = m.predict(X_TEST)
    assert rms(pred[:, 0]) < 0.12 and rms(pred[:, 1], COS) < 0.12
    assert m.n_relevance_vectors_ > max(len(rv) for rv in m.relevance_vectors_)


def test_single_output_updates_touch_only_that_output():
    """moRVM-SARSA: a sample is a target for one action; that output alone learns, with its
    own β."""
    X, Y = two_curves(3)
    m = MultiOutputRVM(n_outputs=2, buffer_size=10, gamma=GAMMA)
    np.testing.assert_array_equal(m.predict(X[:3]), np.zeros((3, 2)))  # the prior before data
    for i in range(0, 60):
        m.partial_fit(X[i : i + 1], Y[i : i + 1, i % 2], output=i % 2)
    snap = [est.predict(X_TEST) for est in m.estimators_]
    m.partial_fit(X[60:61], Y[60:61, 1] + 3.0, output=1)
    np.testing.assert_array_equal(m.estimators_[0].predict(X_TEST), snap[0])
    assert not np.allclose(m.estimators_[1].predict(X_TEST), snap[1])
    assert m.beta_[0] != m.beta_[1]
    assert m.estimators_[0].n_samples_seen_ == 30 and m.estimators_[1].n_samples_seen_ == 31
    with pytest.raises(ValueError, match="output"):
        m.partial_fit(X[:1], Y[:1, 0], output=2)


def test_batch_fit_then_stream_and_snapshot(tmp_path):
    X, Y = two_curves(4)
    m = MultiOutputRVM(gamma=GAMMA, buffer_size=3).fit(X[::2], Y[::2])
    for est in m.estimators_:
        np.testing.assert_array_equal(est.stored_X_, est.relevance_vectors_)
    m.save_npz(tmp_path / "m.npz")
    back = MultiOutputRVM.load_npz(tmp_path / "m.npz")
    np.testing.assert_array_equal(back.predict(X_TEST), m.predict(X_TEST))
    for i in range(1, len(X), 2):
        m.partial_fit(X[i : i + 1], Y[i : i + 1])
        back.partial_fit(X[i : i + 1], Y[i : i + 1])
    np.testing.assert_array_equal(back.predict(X_TEST), m.predict(X_TEST))
    assert np.all(m.predict_gradient(X[:4]).shape == np.array([4, 2, 1]))


def test_multi_output_validation():
    X, Y = two_curves(5, n=20)
    with pytest.raises(ValueError, match="dim 3"):
        MultiOutputRVM().fit(X, Y[:, :, None])
    with pytest.raises(ValueError, match="Y has 2 outputs but the model has 3"):
        MultiOutputRVM(n_outputs=3).fit(X, Y)
    with pytest.raises(ValueError, match="n_outputs"):
        MultiOutputRVM().partial_fit(X, Y[:, 0], output=0)
    with pytest.raises(ValueError, match="Input Y contains NaN"):
        MultiOutputRVM().fit(X, np.where(Y > 0.5, np.nan, Y))


# ---------------------------------------------------------------------------------------
# each sample's fit: warm-started, exact, never below its start
# ---------------------------------------------------------------------------------------
from sbrl.fa.posterior import beta_limits, initial_beta, log_evidence_direct  # noqa: E402
from sbrl.fa.sequential import SparseBayesState, maximise_evidence  # noqa: E402


def _random_problem(rng):
    """A small online-sized problem with a random warm start (as an OnlineRVM builds it)."""
    n = int(rng.integers(2, 40))
    X = rng.uniform(-10, 10, size=(n, 1))
    y = np.sinc(X[:, 0] / np.pi) + 0.1 * rng.standard_normal(n)
    Phi = RBFKernel(float(rng.choice([0.1, 1.0])))(X)
    if rng.random() < 0.3:
        Phi = np.hstack([Phi, np.ones((n, 1))])
    k = int(rng.integers(0, min(n, 8)))
    active = np.sort(rng.choice(n, size=k, replace=False))
    alpha = rng.uniform(0.1, 10.0, size=k)
    limits = beta_limits(y)
    beta = float(np.clip(initial_beta(y), *limits))
    extra = float(rng.integers(0, 5))
    return Phi, y, beta, limits, active, alpha, extra, 0.01 * extra


def test_warm_started_fits_are_exact_and_never_lose_evidence():
    rng = np.random.default_rng(1)
    for _ in range(60):
        Phi, y, beta, limits, active, alpha, extra_n, extra_rss = _random_problem(rng)
        st = SparseBayesState(Phi, y, beta, limits, active=active, alpha=alpha, extra_n=extra_n, extra_rss=extra_rss)
        start = st.L + st.extra_term(st.beta)
        n_iter, converged, path = maximise_evidence([st], 1000, 1e-5, record=True)
        act, a, mu, _ = st.result()
        assert converged and len(path) == n_iter + 1
        assert np.diff(path).min() >= -1e-9 * (1 + abs(path[-1]))
        assert st.L + st.extra_term(st.beta) >= start - 1e-9 * (1 + abs(start))
        assert st.L == pytest.approx(log_evidence_direct(Phi[:, act], y, a, st.beta), rel=1e-8, abs=1e-8)
        np.testing.assert_allclose(st.residuals(), y - Phi[:, act] @ mu, atol=1e-9)


@pytest.mark.parametrize("bias", [False, True])
def test_refreshed_targets_are_the_predictions_to_rounding(bias):
    """The refreshed targets take their kernel values from ``gram_`` (computed by the
    compiled step, libm's exp), ``predict`` from the kernel (numpy's exp): the same weighted
    sums of kernel values that may differ by EXP_ULP, so within EXP_ULP + (number of terms)
    ulp of Σ|w_r k(x, x_r)| (tests/numerics.py; equal bits on CPUs whose two exps agree)."""
    X, y = sorted_sinc(9, n=40)
    m = stream(OnlineRVM(buffer_size=6, gamma=GAMMA, bias=bias), X, y)
    m._refresh_targets()
    terms = np.abs(m._features(m.stored_X_)) @ np.abs(m._weights())
    assert_sum_close(m.stored_t_, m.predict(m.stored_X_), terms, EXP_ULP + len(m._weights()), "refreshed targets")


@pytest.mark.parametrize("bias", [False, True])
def test_multi_output_predict_is_each_outputs_predict(bias):
    X, Y = two_curves(6)
    m = MultiOutputRVM(n_outputs=3, buffer_size=4, gamma=GAMMA, bias=bias)
    for i in range(60):
        m.partial_fit(X[i : i + 1], Y[i : i + 1, i % 2], output=i % 2)  # output 2 never learns
    for Xq in (X_TEST, X_TEST[:1], X_TEST[:3]):
        mean, std = m.predict(Xq, return_std=True)
        np.testing.assert_array_equal(mean, m.predict(Xq))
        for k, est in enumerate(m.estimators_):
            mk, sk = est.predict(Xq, return_std=True)
            np.testing.assert_array_equal(mean[:, k], mk)
            np.testing.assert_array_equal(std[:, k], sk)
    np.testing.assert_array_equal(m.predict(X_TEST[:2])[:, 2], 0.0)


def test_small_predict_fast_path_keeps_inputs_and_errors():
    X, y = sorted_sinc(10, n=40)
    m = stream(OnlineRVM(buffer_size=3, gamma=GAMMA, bounds=([-10.0], [10.0])), X, y)
    x = np.array([[0.5], [-3.0]])
    ref = m.predict(x)
    np.testing.assert_array_equal(ref, m.kernel_(x, m.relevance_vectors_) @ m.coef_)
    for same in (np.asfortranarray(x), x.tolist(), x.astype(np.float32).astype(float), np.array([[0.5, 9], [-3.0, 9]])[:, :1]):
        np.testing.assert_array_equal(m.predict(same), ref)
    np.testing.assert_array_equal(m.predict(np.array([[1], [2]])), m.predict(np.array([[1.0], [2.0]])))
    with pytest.raises(ValueError, match="Input X contains NaN"):
        m.predict(np.array([[np.nan]]))
    with pytest.raises(ValueError, match="X has 2 features, but OnlineRVM is expecting 1"):
        m.predict(np.zeros((1, 2)))
    with pytest.raises(ValueError, match="Expected 2D array"):
        m.predict(np.zeros(1))
    with pytest.raises(ValueError, match="Input y contains NaN"):
        m.partial_fit(np.zeros((1, 1)), [float("nan")])
    assert x.tolist() == [[0.5], [-3.0]]  # inputs untouched


#: How far the compiled rounds' values may be from the Python rounds': the two run the same
#: sequence of operations (the compiled β update sums in numpy's pairwise order), so on
#: IEEE machines they give the same bits; a numpy that summed in another order would move a
#: value by a few ulp of its terms, far below this.
ROUNDS_RTOL = 1e-12


@pytest.mark.parametrize("warm", [False, True])
def test_the_compiled_rounds_are_the_python_rounds(warm):
    """One state's fit runs compiled (maximise_evidence without a recorded path); with a path
    it runs the same rounds in Python (the α loops compiled, the β updates in numpy). Both
    take the same actions (iterations, adds, re-estimates, deletes, the same RVs) and give the
    same values within ROUNDS_RTOL."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        Phi, y, beta, limits, active, alpha, extra_n, extra_rss = _random_problem(rng)
        if not warm:
            active, alpha, extra_n, extra_rss = active[:0], alpha[:0], 0.0, 0.0
        fits = []
        for record in (False, True):
            st = SparseBayesState(Phi, y, beta, limits, active=active, alpha=alpha, extra_n=extra_n,
                                  extra_rss=extra_rss)
            n_iter, converged, _ = maximise_evidence([st], 1000, 1e-5, record=record)
            fits.append((n_iter, converged, st.beta, st.L, *st.result(), st.diagnostics))
        (a, b) = fits
        assert a[:2] == b[:2] and a[-1] == b[-1]  # iterations, convergence, the actions' counts
        assert a[2] == pytest.approx(b[2], rel=ROUNDS_RTOL) and a[3] == pytest.approx(b[3], rel=ROUNDS_RTOL)
        np.testing.assert_array_equal(a[4], b[4])  # the same bases in the model
        for x, z in zip(a[5:-1], b[5:-1]):
            np.testing.assert_allclose(x, z, rtol=ROUNDS_RTOL, atol=ROUNDS_RTOL * np.abs(z).max(initial=0.0))


def test_compiled_bookkeeping_equals_the_numpy_expressions():
    """The compiled incremental/decremental bookkeeping (online.py) gives exactly what the
    numpy expressions it replaced give, ties in closeness included (older dropped first)."""
    from sbrl.fa.online import _buffer_keep, _forget, _grow_store

    rng = np.random.default_rng(3)
    for trial in range(200):
        n, d = int(rng.integers(0, 12)), int(rng.integers(1, 4))
        X = rng.normal(size=(n, d))
        G = RBFKernel(1.0)(np.round(X, 1)) if n else np.zeros((0, 0))  # rounded: tied kernel values
        t, x = rng.normal(size=n), rng.normal(size=d)
        alpha = np.where(rng.random(n) < 0.4, rng.random(n), np.inf)
        k_new, bias, a_b = rng.random(n), bool(trial % 2), (np.inf, 0.5)[trial % 3 == 0]
        Phi, X_all, t_all, a_all, active, act_alpha = _grow_store(G, X, t, alpha, x, 0.25, k_new, 1.0, bias, a_b)
        ref = np.empty((n + 1, n + 1 + bias))
        ref[:n, :n], ref[:n, n], ref[n, :n], ref[n, n] = G, k_new, k_new, 1.0
        if bias:
            ref[:, n + 1] = 1.0
        assert np.array_equal(Phi, ref) and np.array_equal(X_all, np.vstack([X, x]))
        assert np.array_equal(t_all, np.append(t, 0.25)) and np.array_equal(a_all, np.append(alpha, np.inf))
        ref_active = np.flatnonzero(np.isfinite(a_all))
        ref_alpha = a_all[ref_active]
        if bias and np.isfinite(a_b):
            ref_active, ref_alpha = np.append(ref_active, n + 1), np.append(ref_alpha, a_b)
        assert active.dtype == np.int64 and np.array_equal(active, ref_active) and np.array_equal(act_alpha, ref_alpha)
        # the buffer selection of section 3.1.1, as numpy
        rv = np.isfinite(alpha)
        for l in range(4):
            cand = np.flatnonzero(~rv)
            keep = np.ones(n, dtype=bool)
            if len(cand) > l:
                order = (np.argsort(-G[cand][:, rv].max(axis=1), kind="stable") if rv.any()
                         else np.arange(len(cand)))[: len(cand) - l]
                keep[cand[order]] = False
            assert np.array_equal(_buffer_keep(G, rv, l), keep)
            idx = np.flatnonzero(keep)
            for got, want in zip(_forget(G, X, t, alpha, keep), (G[np.ix_(idx, idx)], X[idx], t[idx], alpha[idx])):
                assert np.array_equal(got, want)


class _UncompiledRBF(RBFKernel):
    """The RBF kernel under another type: the online step then takes its kernel column from
    the kernel object instead of computing it compiled."""


class _OtherExpRBF(_UncompiledRBF):
    """The uncompiled kernel with an ``exp`` that rounds otherwise: about 5% of its values
    one ulp off (tests/numerics.py's ``nudged``), as numpy's AVX-512 exp is from libm's."""

    def __call__(self, X, Y=None):
        return nudged(super().__call__(X, Y))


@pytest.mark.parametrize("bias", [False, True])
@pytest.mark.parametrize("bounds", [None, [[-12.0], [12.0]]])
def test_the_compiled_kernel_column_is_the_kernels_to_rounding(bias, bounds):
    """The online step computes an RBF kernel's new column compiled (libm's exp); at every
    step its stored Gram matrix is the kernel object's (numpy's exp) within EXP_ULP."""
    X, y = sorted_sinc(3, n=60)
    X = X[np.random.default_rng(0).permutation(len(X))]
    kern = RBFKernel(GAMMA, bounds)
    fast = OnlineRVM(buffer_size=5, kernel=kern, bias=bias)
    for x_row, t in zip(X, y):
        fast.partial_fit(x_row[None, :], [t])
        assert_ulp(fast.gram_, kern(fast.stored_X_), EXP_ULP, "gram_")


#: How far the predictions of two online fits fed kernel values a few ulp apart may drift
#: over a stream. Not rounding: a fit stops when its α changes fall below ``tol``, and a
#: last-digit change can take one more or one less round or flip a later add/delete
#: decision, so what two such fits share is their predictions, to about the stopping rule's
#: precision (measured: 4e-9 on the worst of these streams; targets are of order 1).
PREDICT_ATOL = 1e-7


@pytest.mark.parametrize("bias", [False, True])
@pytest.mark.parametrize("bounds", [None, [[-12.0], [12.0]]])
@pytest.mark.parametrize("kernel", [_UncompiledRBF, _OtherExpRBF])
def test_fits_fed_kernel_values_ulps_apart_predict_alike(bias, bounds, kernel):
    """The same stream through the compiled kernel column and through the kernel object
    (``_UncompiledRBF``; ``_OtherExpRBF``, whose exp really rounds otherwise, whatever this
    CPU's exps do): the predictions agree within PREDICT_ATOL after every sample."""
    X, y = sorted_sinc(3, n=60)
    X = X[np.random.default_rng(0).permutation(len(X))]
    fast = OnlineRVM(buffer_size=5, kernel=RBFKernel(GAMMA, bounds), bias=bias)
    plain = OnlineRVM(buffer_size=5, kernel=kernel(GAMMA, bounds), bias=bias)
    for x_row, t in zip(X, y):
        fast.partial_fit(x_row[None, :], [t])
        plain.partial_fit(x_row[None, :], [t])
        np.testing.assert_allclose(fast.predict(X_TEST), plain.predict(X_TEST), rtol=0, atol=PREDICT_ATOL)
