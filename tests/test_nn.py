"""Tests of the MLP Q network trained by SCG (neural fitted Q baseline)."""

import numpy as np
import pytest

from sbrl.fa.nn import MLPQNetwork, _jsonable


def _data(n=60, d=3, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 3, size=(n, d))
    y = np.sin(X[:, 0]) + X[:, 1] * X[:, 2] / 4
    return X, y


def _central_diff(fun, x, h=1e-6):
    g = np.zeros_like(x)
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h
        g[i] = (fun(x + e) - fun(x - e)) / (2 * h)
    return g


@pytest.mark.parametrize("hidden", [(), (7,), (5, 4)])
def test_loss_gradient_matches_finite_differences(hidden):
    X, y = _data()
    net = MLPQNetwork(hidden=hidden, scg_iterations=3, bounds=([-2] * 3, [3] * 3),
                      random_state=1).fit(X, y)
    w0 = net.get_weights()
    analytic = net.loss_gradient(X, y)

    def loss_at(w):
        net.set_weights(w)
        return net.loss(X, y)

    numeric = _central_diff(loss_at, w0.copy())
    net.set_weights(w0)
    np.testing.assert_allclose(analytic, numeric, rtol=1e-5, atol=1e-8)


def test_loss_is_half_mean_squared_error():
    X, y = _data()
    net = MLPQNetwork(hidden=(4,), scg_iterations=2, random_state=0).fit(X, y)
    assert net.loss(X, y) == pytest.approx(0.5 * np.mean((net.predict(X) - y) ** 2))


@pytest.mark.parametrize("bounds", [None, ([-2, -2, -2], [3, 3, 3])])
def test_input_gradient_matches_finite_differences(bounds):
    X, y = _data()
    net = MLPQNetwork(hidden=(6, 5), scg_iterations=10, bounds=bounds,
                      random_state=2).fit(X, y)
    G = net.input_gradient(X[:5])
    assert G.shape == (5, 3)
    for i in range(5):
        numeric = _central_diff(lambda x: net.predict(x[None])[0], X[i].copy())
        np.testing.assert_allclose(G[i], numeric, rtol=1e-5, atol=1e-8)


def test_input_gradient_multi_output_shape_and_values():
    X, _ = _data()
    Y = np.column_stack([np.sin(X[:, 0]), X[:, 1] - X[:, 2]])
    net = MLPQNetwork(hidden=(5,), scg_iterations=5, random_state=0).fit(X, Y)
    assert net.predict(X).shape == (len(X), 2)
    G = net.input_gradient(X[:2])
    assert G.shape == (2, 2, 3)
    for j in range(2):
        numeric = _central_diff(lambda x: net.predict(x[None])[0, j], X[0].copy())
        np.testing.assert_allclose(G[0, j], numeric, rtol=1e-5, atol=1e-8)


def test_fits_sinc():
    x = np.linspace(-10, 10, 200)[:, None]
    y = np.sinc(x[:, 0] / np.pi)  # sin(x)/x
    net = MLPQNetwork(hidden=(20, 20), scg_iterations=600, bounds=([-10], [10]),
                      random_state=0).fit(x, y)
    rmse = np.sqrt(np.mean((net.predict(x) - y) ** 2))
    assert rmse < 0.02
    h = np.asarray(net.loss_history_)
    assert np.all(np.diff(h) <= 0)  # SCG accepts only non-increasing steps
    assert net.n_iter_ <= 600


def test_warm_start_continues_from_previous_weights():
    X, y = _data(seed=3)
    a = MLPQNetwork(hidden=(8,), scg_iterations=5, random_state=4).fit(X, y)
    w_after_first = a.get_weights().copy()
    loss_after_first = a.loss(X, y)
    a.fit(X, y)
    # The second call starts where the first stopped ...
    assert a.loss_history_[0] == pytest.approx(loss_after_first)
    assert a.loss(X, y) <= loss_after_first
    assert not np.allclose(a.get_weights(), w_after_first)
    # Without warm start every fit re-initialises (same int seed: same initial weights),
    # so a second fit on the same data lands exactly where the first one did.
    b = MLPQNetwork(hidden=(8,), scg_iterations=5, random_state=4, warm_start=False).fit(X, y)
    np.testing.assert_allclose(b.get_weights(), w_after_first)
    b.fit(X, y)
    np.testing.assert_allclose(b.get_weights(), w_after_first)


def test_determinism_for_a_seed():
    X, y = _data(seed=5)
    p1 = MLPQNetwork(hidden=(6, 6), scg_iterations=15, random_state=7).fit(X, y).predict(X)
    p2 = MLPQNetwork(hidden=(6, 6), scg_iterations=15, random_state=7).fit(X, y).predict(X)
    p3 = MLPQNetwork(hidden=(6, 6), scg_iterations=15, random_state=8).fit(X, y).predict(X)
    np.testing.assert_array_equal(p1, p2)
    assert not np.allclose(p1, p3)
    rng = np.random.default_rng(11)
    p4 = MLPQNetwork(hidden=(3,), scg_iterations=2, random_state=rng).fit(X, y).predict(X)
    p5 = MLPQNetwork(hidden=(3,), scg_iterations=2,
                     random_state=np.random.default_rng(11)).fit(X, y).predict(X)
    np.testing.assert_array_equal(p4, p5)


def test_bounds_normalisation_maps_to_minus_one_one():
    net = MLPQNetwork(hidden=(2,), scg_iterations=0, bounds=([0.0, -5.0], [2.0, 5.0]),
                      random_state=0)
    net.fit(np.array([[1.0, 0.0]]), np.array([0.0]))
    np.testing.assert_allclose(net._normalise(np.array([[0.0, -5.0], [2.0, 5.0]])),
                               [[-1, -1], [1, 1]])


def test_save_load_roundtrip(tmp_path):
    X, y = _data()
    net = MLPQNetwork(hidden=(5, 3), scg_iterations=8, bounds=([-2] * 3, [3] * 3),
                      random_state=0).fit(X, y)
    path = tmp_path / "net.npz"
    net.save_npz(path)
    with np.load(path, allow_pickle=False) as z:  # plain arrays only
        assert "weight_0" in z.files
    other = MLPQNetwork.load_npz(path)
    np.testing.assert_array_equal(other.predict(X), net.predict(X))
    np.testing.assert_array_equal(other.input_gradient(X), net.input_gradient(X))
    assert other.hidden == (5, 3) and other.scg_iterations == 8
    assert _jsonable(other.get_params()) == _jsonable(net.get_params())
    other.fit(X, y)  # a loaded net can keep training (warm start)
    assert other.loss(X, y) <= net.loss(X, y)


@pytest.mark.parametrize("kw, name", [
    (dict(hidden=(0,)), "hidden"), (dict(hidden=(3, -1)), "hidden"),
    (dict(scg_iterations=-1), "scg_iterations"), (dict(scg_iterations=1.5), "scg_iterations"),
    (dict(bounds=([0, 0, 0], [0, 1, 1])), "bounds"),
])
def test_bad_hyperparameters_raise(kw, name):
    X, y = _data()
    with pytest.raises(ValueError, match=name):
        MLPQNetwork(**kw).fit(X, y)


def test_predict_before_fit_raises():
    with pytest.raises(RuntimeError):
        MLPQNetwork().predict(np.zeros((1, 2)))


def test_sklearn_clone_gives_an_unfitted_copy():
    from sklearn.base import clone

    X, y = _data()
    net = MLPQNetwork(hidden=[4, 3], scg_iterations=3, random_state=0).fit(X, y)
    twin = clone(net)
    assert twin.get_params() == net.get_params() and not hasattr(twin, "weights_")
    np.testing.assert_array_equal(twin.fit(X, y).predict(X), net.predict(X))
