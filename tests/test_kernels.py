"""sbrl.kernels: the RBF kernel on bound-normalised inputs, product kernels, gradients."""

import json

import numpy as np
import pytest
from sklearn.base import clone

from sbrl.kernels import ProductKernel, RBFKernel, kernel_from_dict, make_kernel

RNG = np.random.default_rng(0)
BOUNDS = ([-1.2, -0.07, -1.0], [0.6, 0.07, 1.0])  # mountain-car (position, velocity, action)


def _finite_difference(kern, x, Y, h=1e-6):
    G = np.zeros((len(Y), len(x)))
    for i in range(len(x)):
        e = np.zeros(len(x))
        e[i] = h
        G[:, i] = (kern(x[None] + e, Y)[0] - kern(x[None] - e, Y)[0]) / (2 * h)
    return G


def test_rbf_matches_the_formula_on_raw_inputs():
    X, Y = RNG.normal(size=(5, 2)), RNG.normal(size=(4, 2))
    K = RBFKernel(gamma=0.3)(X, Y)
    expected = np.exp(-0.3 * ((X[:, None, :] - Y[None, :, :]) ** 2).sum(-1))
    np.testing.assert_allclose(K, expected, rtol=1e-13)


def test_rbf_normalises_by_bounds():
    lo, hi = np.array(BOUNDS[0]), np.array(BOUNDS[1])
    X = lo + (hi - lo) * RNG.random((6, 3))
    Y = lo + (hi - lo) * RNG.random((3, 3))
    K = RBFKernel(gamma=0.1, bounds=BOUNDS)(X, Y)
    # standardised with the uniform distribution's moments: centre (lo + hi)/2, std (hi - lo)/√12
    sigma = (hi - lo) / np.sqrt(12.0)
    Xn, Yn = (X - (lo + hi) / 2) / sigma, (Y - (lo + hi) / 2) / sigma
    np.testing.assert_allclose(K, np.exp(-0.1 * ((Xn[:, None] - Yn[None]) ** 2).sum(-1)), rtol=1e-12)
    # velocity spans 0.14, position 1.8: without normalisation velocity would not matter;
    # across the whole velocity range the normalised distance is √12 standard deviations
    a, b = np.array([[0.0, -0.07, 0.0]]), np.array([[0.0, 0.07, 0.0]])
    assert RBFKernel(gamma=1.0, bounds=BOUNDS)(a, b)[0, 0] == pytest.approx(np.exp(-12.0))


def test_normalised_inputs_have_zero_mean_unit_variance_under_the_uniform():
    lo, hi = np.array(BOUNDS[0]), np.array(BOUNDS[1])
    X = lo + (hi - lo) * np.random.default_rng(1).random((200000, 3))
    Z = RBFKernel(gamma=1.0, bounds=BOUNDS).normalise(X)
    np.testing.assert_allclose(Z.mean(axis=0), 0.0, atol=0.01)
    np.testing.assert_allclose(Z.std(axis=0), 1.0, atol=0.01)


def test_gram_matrix_is_symmetric_with_unit_diagonal():
    X = RNG.normal(size=(30, 3))
    K = RBFKernel(gamma=2.0)(X)
    assert np.array_equal(K, K.T)
    assert np.all(np.diag(K) == 1.0)
    np.testing.assert_array_equal(RBFKernel().diag(X), np.ones(30))
    assert np.linalg.eigvalsh(K).min() > -1e-10


@pytest.mark.parametrize("gamma", [0.0, -1.0, np.nan, np.inf, "a", True, None])
def test_gamma_is_validated(gamma):
    with pytest.raises(ValueError, match="gamma"):
        RBFKernel(gamma=gamma)


@pytest.mark.parametrize(
    "bounds", [([0.0, 1.0], [1.0, 1.0]), ([0.0], [1.0, 2.0]), ([1.0], [0.0]), ([0.0, np.nan], [1.0, 1.0]), (1.0, 2.0)]
)
def test_bad_bounds_raise(bounds):
    with pytest.raises(ValueError, match="bounds"):
        RBFKernel(bounds=bounds)(np.zeros((1, len(np.atleast_1d(bounds[0])))))


def test_feature_count_must_match_bounds():
    with pytest.raises(ValueError, match="features"):
        RBFKernel(bounds=BOUNDS)(np.zeros((2, 2)))


def test_rbf_gradient_is_the_derivative_in_raw_units():
    kern = RBFKernel(gamma=0.7, bounds=BOUNDS)
    lo, hi = np.array(BOUNDS[0]), np.array(BOUNDS[1])
    x = lo + (hi - lo) * RNG.random(3)
    Y = lo + (hi - lo) * RNG.random((5, 3))
    G = kern.gradient(x, Y)
    assert G.shape == (5, 3)
    np.testing.assert_allclose(G, _finite_difference(kern, x, Y, h=1e-7), rtol=1e-5, atol=1e-7)
    # eq. 5.1 on raw inputs: ∂k/∂x = -2γ k (x - y)
    raw = RBFKernel(gamma=0.7)
    np.testing.assert_allclose(raw.gradient(x, Y), -2 * 0.7 * raw(x[None], Y)[0][:, None] * (x - Y), rtol=1e-12)


def test_product_kernel_is_the_product_of_its_factors():
    ks, ka = RBFKernel(0.5, bounds=([-1.2, -0.07], [0.6, 0.07])), RBFKernel(2.0)
    prod = ProductKernel([ks, ka], dims=[[0, 1], [2]])
    X, Y = RNG.normal(size=(4, 3)) * 0.1, RNG.normal(size=(6, 3)) * 0.1
    np.testing.assert_allclose(prod(X, Y), ks(X[:, :2], Y[:, :2]) * ka(X[:, 2:], Y[:, 2:]), rtol=1e-13)
    np.testing.assert_array_equal(prod.diag(X), np.ones(4))
    # slices select the same columns as index lists
    by_slice = ProductKernel([ks, ka], dims=[slice(0, 2), slice(2, 3)])
    np.testing.assert_array_equal(by_slice(X, Y), prod(X, Y))


@pytest.mark.parametrize("dims", [[[0, 1], [2], [3, 4]], [[0, 1, 2], [2, 3], [4]]])
def test_product_kernel_gradient(dims):
    """State × action × goal (section 5.2.3); the second case overlaps column 2."""
    kern = ProductKernel([RBFKernel(0.4), RBFKernel(1.5, bounds=([-1.0] * len(dims[1]), [1.0] * len(dims[1]))),
                          RBFKernel(0.8)], dims=dims)
    x, Y = RNG.normal(size=5) * 0.5, RNG.normal(size=(7, 5)) * 0.5
    np.testing.assert_allclose(kern.gradient(x, Y), _finite_difference(kern, x, Y), rtol=1e-5, atol=1e-8)


def test_product_kernel_validation():
    with pytest.raises(ValueError, match="dims"):
        ProductKernel([RBFKernel(), RBFKernel()], dims=[[0]])
    with pytest.raises(ValueError, match="kernels"):
        ProductKernel([], dims=[])


def test_round_trip_through_json_and_clone():
    prod = ProductKernel([RBFKernel(0.5, bounds=([0.0], [2.0])), RBFKernel(3.0)], dims=[[0], slice(1, 3)])
    spec = json.loads(json.dumps(prod.to_dict()))
    back = kernel_from_dict(spec)
    X = RNG.normal(size=(5, 3))
    np.testing.assert_array_equal(back(X), prod(X))
    np.testing.assert_array_equal(clone(prod)(X), prod(X))
    rbf = RBFKernel(0.2, bounds=([0.0, 0.0], [1.0, 2.0]))
    assert rbf.get_params() == {"gamma": 0.2, "bounds": ([0.0, 0.0], [1.0, 2.0])}
    rbf.set_params(gamma=0.4)
    assert kernel_from_dict(rbf.to_dict()).gamma == 0.4


def test_plain_config_values_construct_kernels():
    """Hydra passes OmegaConf lists; they must work like Python lists."""
    omegaconf = pytest.importorskip("omegaconf")
    cfg = omegaconf.OmegaConf.create({"gamma": 0.1, "bounds": [[-1.2, -0.07], [0.6, 0.07]]})
    kern = RBFKernel(gamma=cfg.gamma, bounds=cfg.bounds)
    X = np.array([[-1.2, -0.07], [0.6, 0.07]])
    np.testing.assert_allclose(kern(X), RBFKernel(0.1, bounds=([-1.2, -0.07], [0.6, 0.07]))(X))
    assert json.loads(json.dumps(kern.to_dict()))["bounds"] == [[-1.2, -0.07], [0.6, 0.07]]


def test_make_kernel():
    assert isinstance(make_kernel("rbf", 0.3, None), RBFKernel)
    own = RBFKernel(5.0)
    assert make_kernel(own, 0.3, None) is own  # gamma/bounds ignored for an instance
    with pytest.raises(ValueError, match="kernel"):
        make_kernel("poly", 1.0, None)
