"""sbrl.action_search: RV sampling (eq. 5.2), gradient action search (eq. 5.1, §5.1.1) and
their combination, over the one RVM (BlendedRVM), a fitted RVM and the network."""

import numpy as np
import pytest

from sbrl.action_search import (ActionBox, EpsilonGreedyActions, GradientSearch, RVSampling,
                                RVStartedGradientSearch, q_action_gradient, q_action_gradient_rows, q_predict,
                                rv_actions)
from sbrl.fa import RVM
from sbrl.fa.blended import BlendedRVM
from sbrl.fa.nn import MLPQNetwork
from sbrl.kernels import ProductKernel, RBFKernel
from sbrl.policies import EpsilonGreedy

DS, DA = 2, 3  # state and action dims of the toy Q functions
BOX = ActionBox(np.zeros(DA), np.ones(DA))
S_BOUNDS = ([-1.0, -1.0], [1.0, 1.0])
A_BOUNDS = ([0.0] * DA, [1.0] * DA)


def rbf_kernel(gamma=0.5):
    return RBFKernel(gamma, bounds=(S_BOUNDS[0] + A_BOUNDS[0], S_BOUNDS[1] + A_BOUNDS[1]))


def product_kernel():
    """State × action (§5.2.3), each factor with its own width and bounds."""
    return ProductKernel([RBFKernel(0.3, bounds=S_BOUNDS), RBFKernel(0.8, bounds=A_BOUNDS)],
                         dims=[list(range(DS)), list(range(DS, DS + DA))])


def random_model(kernel, n=6, seed=0):
    rng = np.random.default_rng(seed)
    q = BlendedRVM(kernel, DS + DA)
    rv = np.hstack([rng.uniform(-1, 1, (n, DS)), rng.uniform(0, 1, (n, DA))])
    q.set(rv, rng.normal(size=n), 0.3)
    return q


def finite_difference(f, x, h=1e-6):
    g = np.zeros_like(x)
    for i in range(len(x)):
        e = np.zeros_like(x)
        e[i] = h
        g[i] = (f(x + e) - f(x - e)) / (2 * h)
    return g


class CountingQ:
    """Wraps an FA and counts predict calls and rows."""

    def __init__(self, fa):
        self.fa, self.calls, self.rows = fa, 0, []
        self.relevance_vectors_ = fa.relevance_vectors_

    def predict(self, X):
        self.calls += 1
        self.rows.append(len(X))
        return self.fa.predict(X)


# ----- RV sampling (eq. 5.2) -----------------------------------------------------------------------
def test_rv_sampling_picks_the_argmax_among_rv_actions():
    q = random_model(product_kernel(), n=8, seed=1)
    s = np.array([0.2, -0.4])
    cands = q.relevance_vectors_[:, DS:]
    values = [q.predict(np.concatenate([s, a])[None])[0] for a in cands]
    a, value = RVSampling(BOX).search(q, s, np.random.default_rng(0))
    np.testing.assert_array_equal(a, cands[int(np.argmax(values))])
    assert value == pytest.approx(max(values), rel=1e-12)


def test_rv_sampling_removes_duplicate_actions_and_predicts_once():
    """The same action stored in RVs of different states is one candidate (§5.2.2)."""
    rng = np.random.default_rng(2)
    actions = rng.uniform(0, 1, (3, DA))
    rv = np.hstack([rng.uniform(-1, 1, (6, DS)), actions[[0, 1, 0, 2, 1, 0]]])
    q = BlendedRVM(product_kernel(), DS + DA)
    q.set(rv, rng.normal(size=6))
    np.testing.assert_array_equal(rv_actions(q, DA), actions)  # first-occurrence order
    counted = CountingQ(q)
    RVSampling(BOX).select(counted, np.zeros(DS), rng)
    assert counted.calls == 1 and counted.rows == [3]


def test_rv_sampling_max_q_matches_the_per_state_search():
    q = random_model(rbf_kernel(), n=5, seed=3)
    S = np.random.default_rng(3).uniform(-1, 1, (7, DS))
    search = RVSampling(BOX)
    np.testing.assert_allclose(search.max_q(q, S), [search.search(q, s).q for s in S], rtol=1e-12)


@pytest.mark.parametrize("search", [RVSampling(BOX), GradientSearch(BOX), RVStartedGradientSearch(BOX)])
@pytest.mark.parametrize("empty", ["none", "no_bases"])
def test_an_empty_model_gives_a_uniform_random_action_in_the_box(search, empty):
    """No RVs yet: Q does not depend on a, so the action is random (§5.3)."""
    q = None if empty == "none" else BlendedRVM(product_kernel(), DS + DA)
    draws = np.array([search.select(q, np.zeros(DS), np.random.default_rng(k)) for k in range(20)])
    assert all(BOX.contains(a) for a in draws)
    assert len(np.unique(draws, axis=0)) == 20
    # reproducible for a seed
    np.testing.assert_array_equal(search.select(q, np.zeros(DS), np.random.default_rng(5)),
                                  search.select(q, np.zeros(DS), np.random.default_rng(5)))
    assert np.all(search.max_q(q, np.zeros((4, DS))) == 0.0)


def test_rv_sampling_needs_relevance_vectors():
    net = MLPQNetwork(hidden=(3,), scg_iterations=1, random_state=0).fit(np.zeros((4, DS + DA)), np.zeros(4))
    with pytest.raises(TypeError, match="relevance vectors"):
        RVSampling(BOX).select(net, np.zeros(DS))


# ----- the input gradients (eq. 5.1; §5.1.1) ----------------------------------------------------------
@pytest.mark.parametrize("kernel", [rbf_kernel, product_kernel])
def test_rvm_action_gradient_equals_finite_differences(kernel):
    rng = np.random.default_rng(4)
    X = np.hstack([rng.uniform(-1, 1, (40, DS)), rng.uniform(0, 1, (40, DA))])
    y = np.sin(3 * X[:, 0]) + np.cos(4 * X[:, DS]) * X[:, DS + 1]
    fitted = RVM(kernel=kernel()).fit(X, y)
    blended = random_model(kernel(), seed=5)
    for q in (fitted, blended):
        for x in X[:4]:
            fd = finite_difference(lambda a: q.predict(np.concatenate([x[:DS], a])[None])[0], x[DS:].copy())
            np.testing.assert_allclose(q_action_gradient(q, x[None], DA)[0], fd, rtol=1e-5, atol=1e-8)


def test_rbf_action_gradient_is_eq_5_1_in_normalised_units():
    """∂Q/∂a = −2γ (w ⊙ φ)ᵀ (ã − ã') / σ_a: eq. 5.1 on the kernel's normalised inputs,
    divided by the normalisation's σ (the kernel object's scale) to give raw units."""
    kern = rbf_kernel(0.7)
    q = random_model(kern, seed=6)
    x = np.array([0.1, 0.2, 0.3, 0.6, 0.9])
    phi = kern(x[None], q.relevance_vectors_)[0]
    _, inv_sigma = kern.offset_scale()
    xn, rvn = kern.normalise(x[None])[0], kern.normalise(q.relevance_vectors_)
    eq51 = -2 * 0.7 * (q.coef_ * phi) @ (xn - rvn)[:, DS:] * inv_sigma[DS:]
    np.testing.assert_allclose(q_action_gradient(q, x[None], DA)[0], eq51, rtol=1e-12)


def test_network_action_gradient_equals_finite_differences():
    """Back-propagation to the action inputs, wᵀ ⊙ (1 − z²) v^(a)ᵀ (§5.1.1)."""
    rng = np.random.default_rng(7)
    X = np.hstack([rng.uniform(-1, 1, (50, DS)), rng.uniform(0, 1, (50, DA))])
    net = MLPQNetwork(hidden=(6,), scg_iterations=10, random_state=0,
                      bounds=(S_BOUNDS[0] + A_BOUNDS[0], S_BOUNDS[1] + A_BOUNDS[1])).fit(X, X.sum(axis=1))
    # one hidden layer: the closed form of §5.1.1 in the normalised inputs, times 1/scale
    V, W = net.weights_
    z = np.tanh(net._normalise(X[:1]) @ V[1:] + V[0])[0]
    closed = (W[1:, 0] * (1 - z**2)) @ V[1:][DS:].T / net.x_scale_[DS:]
    np.testing.assert_allclose(q_action_gradient(net, X[:1], DA)[0], closed, rtol=1e-12)
    for x in X[:3]:
        fd = finite_difference(lambda a: net.predict(np.concatenate([x[:DS], a])[None])[0], x[DS:].copy())
        np.testing.assert_allclose(q_action_gradient(net, x[None], DA)[0], fd, rtol=1e-5, atol=1e-8)


# ----- gradient search (§5.1) --------------------------------------------------------------------------
def _network():
    rng = np.random.default_rng(8)
    X = np.hstack([rng.uniform(-1, 1, (60, DS)), rng.uniform(0, 1, (60, DA))])
    y = np.sin(4 * X[:, DS]) - (X[:, DS + 1] - 0.3) ** 2 + X[:, 0] * X[:, DS + 2]
    return MLPQNetwork(hidden=(8,), scg_iterations=30, random_state=1,
                       bounds=(S_BOUNDS[0] + A_BOUNDS[0], S_BOUNDS[1] + A_BOUNDS[1])).fit(X, y)


@pytest.mark.parametrize("fa", ["blended_product", "network"])
def test_gradient_search_stays_in_the_box_and_never_lowers_q(fa):
    q = random_model(product_kernel(), n=10, seed=9) if fa == "blended_product" else _network()
    search = GradientSearch(BOX, max_iter=15, start="previous")
    rng = np.random.default_rng(10)
    starts = [rng.uniform(0, 1, DA) for _ in range(6)] + [np.zeros(DA), np.ones(DA), np.array([0.0, 1.0, 0.5])]
    for a0 in starts:
        s = rng.uniform(-1, 1, DS)
        a, value = search.search(q, s, rng, start=a0)
        assert BOX.contains(a)
        q0 = q_predict(q, np.concatenate([s, a0])[None])[0]
        assert value >= q0
        assert value == pytest.approx(q_predict(q, np.concatenate([s, a])[None])[0], rel=1e-12, abs=1e-15)


def test_gradient_search_climbs_to_a_single_basis_peak():
    """One positive RBF basis at a': Q(s, ·) peaks at a' — the search from elsewhere gets there."""
    q = BlendedRVM(product_kernel(), DS + DA)
    peak = np.array([0.3, 0.6, 0.45])
    q.set(np.concatenate([[0.0, 0.0], peak])[None], np.array([2.0]))
    a, value = GradientSearch(BOX, max_iter=50, start="previous").search(q, np.zeros(DS), start=np.full(DA, 0.8))
    np.testing.assert_allclose(a, peak, atol=1e-4)
    assert value == pytest.approx(2.0, rel=1e-6)


def test_gradient_search_reaches_a_face_when_the_peak_lies_outside():
    """The peak beyond a = 1 in the first action: the optimum is on the face, a_0 = 1."""
    q = BlendedRVM(RBFKernel(1.0), DS + DA)
    q.set(np.array([[0.0, 0.0, 1.4, 0.5, 0.5]]), np.array([1.0]))
    a, _ = GradientSearch(BOX, max_iter=50, start="previous").search(q, np.zeros(DS), start=np.full(DA, 0.4))
    assert BOX.contains(a)
    np.testing.assert_allclose(a, [1.0, 0.5, 0.5], atol=1e-3)


def test_gradient_search_starts_from_the_best_rv_action():
    q = random_model(product_kernel(), n=8, seed=11)
    s = np.array([0.5, 0.5])
    rv = RVSampling(BOX).search(q, s)
    grad = GradientSearch(BOX, max_iter=0)  # no iterations: the start itself
    a, value = grad.search(q, s)
    np.testing.assert_array_equal(a, rv.action)
    assert value == pytest.approx(rv.q, rel=1e-12)


def test_rv_started_search_is_at_least_rv_sampling():
    q = random_model(product_kernel(), n=8, seed=12)
    rng = np.random.default_rng(12)
    for _ in range(4):
        s = rng.uniform(-1, 1, DS)
        best_rv = RVSampling(BOX).search(q, s).q
        a, value = RVStartedGradientSearch(BOX, max_iter=10).search(q, s)
        assert BOX.contains(a) and value >= best_rv
    limited = RVStartedGradientSearch(BOX, max_iter=10, max_starts=2).search(q, s)
    assert limited.q >= RVSampling(BOX).search(q, s).q


def test_epsilon_greedy_actions():
    q = random_model(product_kernel(), seed=13)
    s = np.zeros(DS)
    explore = EpsilonGreedyActions(RVSampling(BOX), EpsilonGreedy(1.0, 1.0, factor=1.0))
    rng = np.random.default_rng(0)
    draws = np.array([explore.select(q, s, rng) for _ in range(10)])
    assert all(BOX.contains(a) for a in draws) and len(np.unique(draws, axis=0)) == 10
    exploit = EpsilonGreedyActions(RVSampling(BOX), EpsilonGreedy(1e-9, 1e-9, factor=1.0))
    np.testing.assert_array_equal(exploit.select(q, s, rng), RVSampling(BOX).select(q, s))


def test_blended_rvm_snapshot_round_trip(tmp_path):
    q = random_model(product_kernel(), seed=14)
    q.save_npz(tmp_path / "q.npz")
    from sbrl.fa import load_npz

    back = load_npz(tmp_path / "q.npz")
    X = np.hstack([np.zeros((3, DS)), np.full((3, DA), 0.5)])
    np.testing.assert_array_equal(back.predict(X), q.predict(X))


# ----- the lockstep search for the Bellman max (max_q / search_batch) ---------------------------------
class RowWise:
    """An FA evaluated one row at a time, so that a row gets the bits of a one-row call
    (BLAS rounds a many-row product differently from a one-row one)."""

    def __init__(self, fa):
        self.fa = fa
        if hasattr(fa, "relevance_vectors_"):
            self.relevance_vectors_ = fa.relevance_vectors_

    def predict(self, X):
        return np.array([q_predict(self.fa, x[None])[0] for x in X])

    def predict_gradient(self, X):
        return np.vstack([q_action_gradient(self.fa, x[None], X.shape[1]) for x in X])


def _searches(max_iter=20):
    return [GradientSearch(BOX, max_iter=max_iter), GradientSearch(BOX, max_iter=max_iter, start="previous"),
            RVStartedGradientSearch(BOX, max_iter=max_iter, max_starts=2)]


def _fitted_rvm():
    rng = np.random.default_rng(4)
    X = np.hstack([rng.uniform(-1, 1, (25, DS)), rng.uniform(0, 1, (25, DA))])
    return RVM(kernel=product_kernel()).fit(X, np.sin(3 * X[:, 0]) + np.cos(4 * X[:, DS]) * X[:, DS + 1])


@pytest.mark.parametrize("fa", ["blended_product", "blended_rbf", "fitted_rvm", "network"])
@pytest.mark.parametrize("given", [False, True])
def test_lockstep_max_q_is_the_per_state_search_exactly_for_row_exact_evaluations(fa, given):
    """With FA values and gradients that do not depend on the batch, the lockstep SCG is the
    per-state loop bit for bit — every state's σ, β, δ, α, Δ, successes, restarts and stop."""
    q = RowWise({"blended_product": lambda: random_model(product_kernel(), n=10, seed=20),
                 "blended_rbf": lambda: random_model(rbf_kernel(), n=10, seed=21),
                 "fitted_rvm": _fitted_rvm, "network": _network}[fa]())
    rng = np.random.default_rng(22)
    S, starts = rng.uniform(-1, 1, (10, DS)), rng.uniform(0, 1, (10, DA))
    starts[:3] = [np.zeros(DA), np.ones(DA), [0.0, 1.0, 0.5]]  # starts on faces
    starts = starts if given else None
    for search in _searches():
        loop = [search.search(q, s, None, None if starts is None else starts[i]) for i, s in enumerate(S)]
        A, values = search.search_batch(q, S, starts)
        np.testing.assert_array_equal(values, [r.q for r in loop])
        np.testing.assert_array_equal(A, [r.action for r in loop])
        np.testing.assert_array_equal(search.max_q(q, S, starts), values)


@pytest.mark.parametrize("fa", ["blended_product", "fitted_rvm", "network"])
def test_lockstep_max_q_with_batched_fa_calls(fa):
    """The real FAs, many rows per call (the network's input_gradient, BlendedRVM.input_gradient,
    the fitted RVM through expansion_gradient): every result is a valid ascent, and it
    equals the per-state search to rtol 1e-9 where the search starts near a maximum (the
    best RV action). (From an arbitrary start a 20-iteration ascent is not converged and
    SCG's finite-difference curvature, σ = 1e-6/|d|, magnifies the 1-ulp rounding
    differences of a batched FA evaluation: the two are then different valid ascents.)"""
    q = {"blended_product": lambda: random_model(product_kernel(), n=10, seed=23),
         "fitted_rvm": _fitted_rvm, "network": _network}[fa]()
    rng = np.random.default_rng(24)
    S, starts = rng.uniform(-1, 1, (15, DS)), rng.uniform(0, 1, (15, DA))
    for search in _searches():
        A, values = search.search_batch(q, S, starts)
        assert all(BOX.contains(a) for a in A)
        np.testing.assert_allclose(values, q_predict(q, np.hstack([S, A])), rtol=1e-12, atol=1e-15)
        loop = np.array([search.search(q, s, None, starts[i]).q for i, s in enumerate(S)])
        if search.start == "previous" and not isinstance(search, RVStartedGradientSearch):
            assert np.all(values >= q_predict(q, np.hstack([S, starts])))
        elif fa != "network":  # started at RV actions
            np.testing.assert_allclose(values, loop, rtol=1e-9)


@pytest.mark.parametrize("kernel", [rbf_kernel, product_kernel])
def test_row_vectorised_rvm_gradient_equals_predict_gradient(kernel):
    q, rvm = random_model(kernel(), n=15, seed=25), _fitted_rvm()
    rng = np.random.default_rng(25)
    X = np.hstack([rng.uniform(-1, 1, (20, DS)), rng.uniform(0, 1, (20, DA))])
    np.testing.assert_allclose(q.input_gradient(X), q.predict_gradient(X), rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(q_action_gradient_rows(rvm, X, DA), q_action_gradient(rvm, X, DA),
                               rtol=1e-10, atol=1e-13)
    assert np.all(BlendedRVM(kernel(), DS + DA).input_gradient(X) == 0.0)


def test_lockstep_max_q_of_an_empty_model_is_the_constant():
    for search in _searches():
        A, values = search.search_batch(None, np.zeros((3, DS)))
        np.testing.assert_array_equal(A, np.tile(BOX.centre, (3, 1)))
        assert np.all(values == 0.0)


# ----- the compiled objective and search (sbrl.action_objectives) ----------------------------------------
def _deep_network():
    rng = np.random.default_rng(30)
    X = np.hstack([rng.uniform(-1, 1, (60, DS)), rng.uniform(0, 1, (60, DA))])
    return MLPQNetwork(hidden=(6, 5), scg_iterations=30, random_state=2,
                       bounds=(S_BOUNDS[0] + A_BOUNDS[0], S_BOUNDS[1] + A_BOUNDS[1])).fit(X, np.cos(3 * X[:, DS]))


COMPILED_FAS = {"blended_rbf": lambda: random_model(rbf_kernel(), n=12, seed=31),
                "blended_product": lambda: random_model(product_kernel(), n=12, seed=32),
                "blended_raw_rbf": lambda: random_model(RBFKernel(0.7), n=12, seed=33),
                "fitted_rvm": _fitted_rvm, "network": _network, "deep_network": _deep_network}


@pytest.mark.parametrize("fa", sorted(COMPILED_FAS))
def test_compiled_objective_is_minus_q_and_its_u_gradient(fa):
    """f(u) = −Q(s, a(u)) by the FA's predict and g(u) = −∂Q/∂a ⊙ ∂a/∂u by its input
    gradient, to rounding, at random states and u (faces included)."""
    from sbrl.action_objectives import compiled_objective

    q = COMPILED_FAS[fa]()
    rng = np.random.default_rng(34)
    search = GradientSearch(BOX)
    for _ in range(5):
        s, u = rng.uniform(-1, 1, DS), rng.uniform(-2, 2, DA)
        u[0] = np.pi / 2  # a = high exactly
        obj = compiled_objective(q, s, BOX)
        assert obj is not None
        a = search._action_of(u[None])[0]
        x = np.concatenate([s, a])[None]
        assert obj.f(u, obj.params) == pytest.approx(-q_predict(q, x)[0], rel=1e-12, abs=1e-14)
        du = (BOX.high - BOX.low) * np.cos(u) / 2.0
        np.testing.assert_allclose(obj.g(u, obj.params), -q_action_gradient(q, x, DA)[0] * du, rtol=1e-9, atol=1e-13)


def test_no_compiled_objective_for_an_unknown_fa_or_kernel():
    from sbrl.action_objectives import compiled_objective

    wrapped = RowWise(random_model(rbf_kernel(), n=5, seed=35))
    assert compiled_objective(wrapped, np.zeros(DS), BOX) is None
    assert compiled_objective(BlendedRVM(rbf_kernel(), DS + DA), np.zeros(DS), BOX) is None  # no bases
    # a product kernel whose action factor also sees a state column
    mixed = ProductKernel([RBFKernel(0.3, bounds=S_BOUNDS), RBFKernel(0.8)], dims=[[0, 1], [1, 2, 3, 4]])
    assert compiled_objective(random_model(mixed, n=5, seed=36), np.zeros(DS), BOX) is None


@pytest.mark.parametrize("fa", sorted(COMPILED_FAS))
def test_compiled_search_agrees_with_the_numpy_search(fa):
    """The compiled and numpy searches are the same ascent to rounding: equal Q where both
    start near a maximum (the best RV action); from an arbitrary start both are valid ascents
    (in the box, never below the start), equal to 1e-6 (rounding magnified by SCG's
    finite-difference curvature, as in the lockstep test above)."""
    q = COMPILED_FAS[fa]()
    rng = np.random.default_rng(37)
    S, starts = rng.uniform(-1, 1, (12, DS)), rng.uniform(0, 1, (12, DA))
    for fast, slow in [(GradientSearch(BOX), GradientSearch(BOX, compiled=False)),
                       (GradientSearch(BOX, start="previous"), GradientSearch(BOX, start="previous", compiled=False)),
                       (RVStartedGradientSearch(BOX, max_starts=3), RVStartedGradientSearch(BOX, max_starts=3, compiled=False))]:
        a = [fast.search(q, s, None, starts[i]) for i, s in enumerate(S)]
        b = [slow.search(q, s, None, starts[i]) for i, s in enumerate(S)]
        qa, qb = np.array([r.q for r in a]), np.array([r.q for r in b])
        assert all(BOX.contains(r.action) for r in a)
        np.testing.assert_allclose(qa, q_predict(q, np.hstack([S, [r.action for r in a]])), rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(qa, qb, rtol=1e-6, atol=1e-9)
        if fast.start == "previous" and not isinstance(fast, RVStartedGradientSearch):
            assert np.all(qa >= q_predict(q, np.hstack([S, starts])))
        A, values = fast.search_batch(q, S, starts)  # the Bellman max: the same per-state searches
        np.testing.assert_array_equal(values, qa)
        np.testing.assert_array_equal(A, [r.action for r in a])


@pytest.mark.parametrize("fa", ["blended_rbf", "blended_product", "blended_raw_rbf", "fitted_rvm"])
def test_factorised_rv_sampling_is_rv_sampling(fa):
    """Scores by the kernel's split at the action columns are predict's to rounding, so the
    same actions and Bellman maxima; a kernel that does not split falls back to predict."""
    q = COMPILED_FAS[fa]()
    rng = np.random.default_rng(38)
    S = rng.uniform(-1, 1, (15, DS))
    plain, fast = RVSampling(BOX), RVSampling(BOX, factorised=True)
    for s in S:
        a, b = plain.search(q, s), fast.search(q, s)
        np.testing.assert_array_equal(a.action, b.action)
        assert b.q == pytest.approx(a.q, rel=1e-12, abs=1e-14)
    np.testing.assert_allclose(fast.max_q(q, S), plain.max_q(q, S), rtol=1e-12, atol=1e-14)
    mixed = ProductKernel([RBFKernel(0.3, bounds=S_BOUNDS), RBFKernel(0.8)], dims=[[0, 1], [1, 2, 3, 4]])
    m = random_model(mixed, n=5, seed=39)
    np.testing.assert_array_equal(fast.max_q(m, S), plain.max_q(m, S))
