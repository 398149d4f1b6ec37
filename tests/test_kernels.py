"""sbrl.kernels: the RBF kernel on bound-normalised inputs, product kernels, gradients."""

import copy
import json
import pickle

import numpy as np
import pytest
from scipy.spatial.distance import cdist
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


# ---------------------------------------------------------------------------------------
# the low-overhead paths: the kernel's values, bit for bit; a cache that follows set_params
# ---------------------------------------------------------------------------------------
def _cdist_reference(kern, X, Y):
    """The plain formula: exp(−γ · cdist(X̃, Ỹ)²), as the kernel computed it before its fast
    paths (``K *= −γ; exp``)."""
    K = cdist(kern.normalise(X), kern.normalise(Y), "sqeuclidean")
    K *= -float(kern.gamma)
    return np.exp(K, out=K)


def _assert_same_kernel(K, ref, gamma_d2, d):
    """Two evaluations of exp(−γ d²) whose d² was summed by two code paths (the compiled
    loop, cdist): each d² is within d·ε of the other's (sums of d non-negative squares;
    another order, or a fused multiply-add where the CPU contracts one), so each kernel value
    is within ((d + 1)·γd² + 2)·ε of the other relatively (exp's relative change is the
    exponent's absolute change; one more rounding each of γ·d² and of exp)."""
    K, ref = np.asarray(K), np.asarray(ref)
    assert K.shape == ref.shape
    bound = ((d + 1) * np.abs(gamma_d2) + 2) * np.finfo(float).eps * ref
    assert np.all(np.abs(K - ref) <= bound), np.abs(K - ref).max()


@pytest.mark.parametrize("d", [1, 2, 3, 7, 8, 11])
@pytest.mark.parametrize("bounded", [False, True])
def test_fast_rbf_is_the_kernel_to_rounding(d, bounded):
    """Small matrices (the online RVMs' per-step calls, compiled below 8 features) and large
    ones (cdist) give the cdist formula's values to rounding (on x86-64 CPUs, where neither
    contracts the squares into a fused multiply-add, bit for bit); one path called on raw
    inputs, on pre-normalised rows (normalised_matrix) or on non-contiguous inputs gives the
    same bits, which is a property of the code."""
    rng = np.random.default_rng(d)
    kern = RBFKernel(0.37, bounds=([-2.0] * d, [3.0] * d) if bounded else None)
    X, Y = rng.uniform(-2, 3, size=(5, d)), rng.uniform(-2, 3, size=(13, d))
    exponent = lambda A, B: -0.37 * cdist(kern.normalise(A), kern.normalise(B), "sqeuclidean")  # noqa: E731
    ref = _cdist_reference(kern, X, Y)
    K = kern(X, Y)
    _assert_same_kernel(K, ref, exponent(X, Y), d)
    np.testing.assert_array_equal(kern.normalised_matrix(kern.normalise(X), kern.normalise(Y)), K)
    np.testing.assert_array_equal(kern(np.asfortranarray(X), np.hstack([Y, Y])[:, :d]), K)
    np.testing.assert_array_equal(kern(X[:1], Y), K[:1])
    _assert_same_kernel(kern(X), _cdist_reference(kern, X, X), exponent(X, X), d)
    np.testing.assert_array_equal(kern.normalised_matrix(kern.normalise(X)), kern(X))
    big = rng.uniform(-2, 3, size=(400, d))  # 400 × 13 entries: past the compiled path's size
    K_big = kern(big, Y)
    np.testing.assert_array_equal(K_big, _cdist_reference(kern, big, Y))  # the same cdist path
    _assert_same_kernel(np.vstack([kern(big[i : i + 40], Y) for i in range(0, 400, 40)]), K_big,
                        exponent(big, Y), d)


def test_expansion_is_the_weighted_kernel_sum():
    kern = RBFKernel(0.7, bounds=BOUNDS)
    lo, hi = np.array(BOUNDS[0]), np.array(BOUNDS[1])
    rng = np.random.default_rng(3)
    X, C, w = lo + (hi - lo) * rng.random((4, 3)), lo + (hi - lo) * rng.random((25, 3)), rng.normal(size=25)
    f = kern.expansion(X, kern.normalise(C), w)
    np.testing.assert_allclose(f, kern(X, C) @ w, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(kern.expansion(X[:1], kern.normalise(C), w), f[:1], rtol=0, atol=0)
    assert kern.expansion(X, np.zeros((0, 3)), np.zeros(0)).tolist() == [0.0] * 4
    with pytest.raises(ValueError, match="features"):
        kern.expansion(X[:, :2], kern.normalise(C), w)


def test_cached_parameters_follow_set_params_and_stay_out_of_the_state():
    X = np.random.default_rng(4).uniform(-1, 1, size=(6, 2))
    bounds = [[-1.0, -2.0], [1.0, 2.0]]
    kern = RBFKernel(0.5, bounds=bounds)
    state = pickle.dumps(kern)
    K = kern(X)
    parts = kern.parts()
    assert kern.parts() is parts  # read once
    assert parts.gamma == 0.5 and parts.n_features == 2
    offset, scale = kern.offset_scale()
    assert not offset.flags.writeable and not scale.flags.writeable
    # the cache is no parameter: params, dict, pickle (hence joblib.hash), clone, copies
    assert kern.get_params() == {"gamma": 0.5, "bounds": bounds}
    assert kern.to_dict() == {"type": "RBFKernel", "gamma": 0.5, "bounds": bounds}
    assert pickle.dumps(kern) == state
    for other in (clone(kern), copy.deepcopy(kern), copy.copy(kern), pickle.loads(pickle.dumps(kern))):
        assert set(vars(other)) <= {"gamma", "bounds"}
        np.testing.assert_array_equal(other(X), K)
    # set_params / assignment re-read the parameters
    kern.set_params(gamma=1.0)
    assert kern.parts() is not parts
    np.testing.assert_array_equal(kern(X), RBFKernel(1.0, bounds=bounds)(X))
    kern.bounds = [[-2.0, -2.0], [2.0, 2.0]]
    np.testing.assert_array_equal(kern(X), RBFKernel(1.0, bounds=[[-2.0, -2.0], [2.0, 2.0]])(X))
    same = kern.bounds
    same[1][0] = 4.0  # modified in place, then set again: re-read too
    kern.set_params(bounds=same)
    np.testing.assert_array_equal(kern(X), RBFKernel(1.0, bounds=[[-2.0, -2.0], [4.0, 2.0]])(X))
    kern.set_params(bounds=None)
    assert kern.n_features is None
    np.testing.assert_array_equal(kern(X), RBFKernel(1.0)(X))
    # invalid values raise on use, every time, and valid ones work again
    kern.set_params(gamma=-1.0)
    for _ in range(2):
        with pytest.raises(ValueError, match="gamma"):
            kern(X)
    kern.set_params(gamma=1.0, bounds=[[0.0], [0.0]])
    with pytest.raises(ValueError, match="bounds"):
        kern.normalise(X[:, :1])
    kern.set_params(bounds=bounds)
    np.testing.assert_array_equal(kern(X), RBFKernel(1.0, bounds=bounds)(X))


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
