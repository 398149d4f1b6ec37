"""sbrl.fa.RVM and FixedBasisRVM: closed forms, the sequential algorithm's invariants,
accuracy on Tipping's sinc, robustness, validation, sklearn conventions, snapshots."""

import json
import warnings

import numba
import numpy as np
import pytest
from scipy.stats import multivariate_normal
from sklearn.base import clone
from sklearn.exceptions import ConvergenceWarning, NotFittedError

from sbrl.fa import RVM, FixedBasisRVM, MultiOutputRVM, OnlineRVM, load_npz, save_npz
from sbrl.fa import posterior as core

from numerics import assert_sum_close
from sbrl.fa.rvm import design_matrix
from sbrl.fa.sequential import REFERENCE_MAX_COSINE, SparseBayesState, maximise_evidence, update_beta
from sbrl.kernels import ProductKernel, RBFKernel

GAMMA = 0.1  # on raw x in [-10, 10]: the width Tipping's sinc needs


def sinc_data(seed=0, n=100, noise=0.1):
    rng = np.random.default_rng(seed)
    x = np.linspace(-10, 10, n)[:, None]
    return x, np.sinc(x[:, 0] / np.pi) + noise * rng.standard_normal(n)


X_TEST = np.linspace(-10, 10, 1000)[:, None]
F_TEST = np.sinc(X_TEST[:, 0] / np.pi)


def rms(model, X=X_TEST, f=F_TEST):
    return float(np.sqrt(np.mean((model.predict(X) - f) ** 2)))


def design(model, X):
    """φ(x) of a fitted single-output model, built from its public attributes only."""
    Phi = model.kernel_(X, model.relevance_vectors_)
    return np.hstack([Phi, np.ones((len(X), 1))]) if model.bias else Phi


@pytest.fixture(scope="module")
def sinc_fit():
    X, y = sinc_data()
    return X, y, RVM(gamma=GAMMA).fit(X, y)


# ---------------------------------------------------------------------------------------
# closed forms
# ---------------------------------------------------------------------------------------
def test_posterior_is_the_closed_form_of_eq_2_11_and_the_evidence_of_eq_2_12():
    rng = np.random.default_rng(1)
    Phi, t = rng.normal(size=(20, 4)), rng.normal(size=20)
    alpha, beta = rng.uniform(0.1, 3.0, size=4), 2.5
    post = core.posterior(Phi, t, alpha, beta)
    Sigma = np.linalg.inv(beta * Phi.T @ Phi + np.diag(alpha))
    np.testing.assert_allclose(post.sigma, Sigma, rtol=1e-10)
    np.testing.assert_allclose(post.mu, beta * Sigma @ Phi.T @ t, rtol=1e-10)
    C = np.eye(20) / beta + Phi @ np.diag(1 / alpha) @ Phi.T  # eq. 2.12
    assert post.log_evidence == pytest.approx(multivariate_normal(np.zeros(20), C).logpdf(t), rel=1e-10)
    np.testing.assert_allclose(post.gamma, 1 - alpha * np.diag(Sigma), rtol=1e-10)
    assert core.log_evidence_direct(Phi, t, alpha, beta) == pytest.approx(post.log_evidence, rel=1e-10)
    empty = core.posterior(np.zeros((20, 0)), t, np.zeros(0), beta)
    assert empty.log_evidence == pytest.approx(multivariate_normal(np.zeros(20), np.eye(20) / beta).logpdf(t))


@pytest.mark.parametrize("bias", [False, True])
def test_fitted_state_satisfies_eq_2_11_for_its_alpha_and_beta(bias):
    """Given the learned α and β, μ and Σ are exactly the closed form on the training data,
    and log_marginal_likelihood_ is the Gaussian evidence of eq. 2.12 (α in raw units)."""
    X, y = sinc_data(seed=3)
    m = RVM(gamma=GAMMA, bias=bias).fit(X, y)
    Phi = design(m, X)
    alpha = np.append(m.alpha_, m.intercept_alpha_) if bias else m.alpha_
    on = np.isfinite(alpha)
    Phi, alpha = Phi[:, on], alpha[on]
    Sigma = np.linalg.inv(m.beta_ * Phi.T @ Phi + np.diag(alpha))
    np.testing.assert_allclose(m.sigma_[np.ix_(on, on)], Sigma, rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(np.append(m.coef_, m.intercept_)[on] if bias else m.coef_,
                               m.beta_ * Sigma @ Phi.T @ y, rtol=1e-7, atol=1e-10)
    C = np.eye(len(y)) / m.beta_ + Phi @ np.diag(1 / alpha) @ Phi.T
    assert m.log_marginal_likelihood_ == pytest.approx(multivariate_normal(np.zeros(len(y)), C).logpdf(y), rel=1e-8)


def test_predict_std_is_eq_2_16_at_random_points(sinc_fit):
    _, _, m = sinc_fit
    Xq = np.random.default_rng(2).uniform(-12, 12, size=(25, 1))
    mean, std = m.predict(Xq, return_std=True)
    Phi = np.exp(-GAMMA * (Xq - m.relevance_vectors_[:, 0][None, :]) ** 2)
    if m.bias:
        Phi = np.hstack([Phi, np.ones((len(Xq), 1))])
    np.testing.assert_allclose(mean, Phi @ np.append(m.coef_, m.intercept_), rtol=1e-12)
    np.testing.assert_allclose(std, np.sqrt(1 / m.beta_ + np.einsum("ij,jk,ik->i", Phi, m.sigma_, Phi)), rtol=1e-12)
    np.testing.assert_array_equal(m.predict(Xq), mean)


def test_each_action_is_exact_and_the_statistics_match_a_full_recomputation():
    """Action by action: the tracked L equals an independent recomputation from α, β (QR of
    the stacked design), it never falls, and the rank-one Σ, μ, S, Q equal a fresh
    factorisation's."""
    X, y = sinc_data(seed=1, n=80)
    Phi, exempt = design_matrix(RBFKernel(GAMMA)(X), True)
    st = SparseBayesState(Phi, y, core.initial_beta(y), core.beta_limits(y), exempt=exempt)
    kinds, L_prev = set(), st.L
    for it in range(120):
        M0 = st.M
        status, n = st.alpha_loop(1, 0.0)
        if status == 0:
            break
        kinds.add("add" if st.M > M0 else "delete" if st.M < M0 else "reestimate")
        act, a = st.active, st.alpha[: st.M] * st.scale[st.active] ** 2
        assert st.L == pytest.approx(core.log_evidence_direct(Phi[:, act], y, a, st.beta), rel=1e-10, abs=1e-9)
        assert st.L > L_prev
        S, Q, mu, Sig = st.S.copy(), st.Q.copy(), st.mu[: st.M].copy(), st.Sig[: st.M, : st.M].copy()
        st.refresh()
        np.testing.assert_allclose(S / st.beta, st.S / st.beta, atol=1e-9)
        np.testing.assert_allclose(Q / st.beta, st.Q / st.beta, atol=1e-9)
        np.testing.assert_allclose(mu, st.mu[: st.M], atol=1e-9)
        np.testing.assert_allclose(Sig, st.Sig[: st.M, : st.M], atol=1e-9)
        if it % 10 == 9:
            update_beta([st], st.beta_limits)
        L_prev = st.L
    assert kinds == {"add", "reestimate", "delete"}


def _friedman3(n=120, seed=0):
    from sklearn.datasets import make_friedman3

    X, y = make_friedman3(n, noise=0.1, random_state=seed)
    return (X - X.mean(0)) / X.std(0), y


@pytest.mark.parametrize("beta", [1e4, 1e6])
def test_evidence_never_falls_on_near_duplicate_bases(beta):
    """The ill-conditioned case: Friedman #3, γ = 0.1, β fixed and large, where
    near-duplicate candidates abound (S/β down to 1e-9). Every accepted action raises the
    exact evidence (an independent recomputation after each), and the tracked value is it."""
    X, y = _friedman3()
    Phi, exempt = design_matrix(RBFKernel(0.1)(X), True)
    st = SparseBayesState(Phi, y, beta, (1e-6, 1e12), exempt=exempt)
    exact = []
    for _ in range(150):
        status, _ = st.alpha_loop(1, 1e-5)
        act, a = st.active, st.alpha[: st.M] * st.scale[st.active] ** 2
        exact.append(core.log_evidence_direct(Phi[:, act], y, a, beta))
        assert st.L == pytest.approx(exact[-1], rel=1e-6)  # β = 1e6: cond(Σ⁻¹) ~ 1e12
        if status == 0:
            break
    assert np.diff(exact).min() >= -1e-9 * abs(exact[-1])
    # past M_cand/16 computed columns the adds read Φᵀφ_i from the Gram matrix: covered above
    assert st.diagnostics["gram"] and st.diagnostics["columns"] == 16
    m = RVM(gamma=0.1, fit_beta=False, beta_init=beta).fit(X, y)
    assert m.converged_ and np.diff(m.scores_).min() >= -1e-9 * abs(m.scores_[-1])


def test_first_iteration_is_the_papers_initialisation():
    """Starting empty, the first add is the candidate with the largest normalised |φᵀt|."""
    X, y = sinc_data(seed=4)
    with pytest.warns(ConvergenceWarning, match="max_iter=1"):
        m = RVM(gamma=GAMMA, bias=False, max_iter=1, fit_beta=False).fit(X, y)
    assert not m.converged_ and m.n_iter_ == 1
    K = RBFKernel(GAMMA)(X)
    assert m.relevance_indices_.tolist() == [int(np.argmax(np.abs(K.T @ y) / np.linalg.norm(K, axis=0)))]
    beta = core.initial_beta(y)
    phi = K[:, m.relevance_indices_[0]]
    # α = ‖φ‖² / ((φᵀt)²/‖φ‖² − 1/β), the single-basis optimum
    assert m.alpha_[0] == pytest.approx(phi @ phi / ((phi @ y) ** 2 / (phi @ phi) - 1 / beta), rel=1e-10)


@pytest.mark.parametrize("bias", [False, True])
@pytest.mark.parametrize("seed", [0, 5])
def test_evidence_never_decreases(seed, bias):
    X, y = sinc_data(seed=seed)
    m = RVM(gamma=GAMMA, bias=bias).fit(X, y)
    steps = np.diff(m.scores_)
    assert len(m.scores_) == m.n_iter_ + 1
    assert steps.min() >= -1e-9 * abs(m.scores_[-1]), steps.min()
    assert m.scores_[-1] == pytest.approx(m.log_marginal_likelihood_, rel=1e-10)
    assert m.converged_  # the stopping rule ended it, not max_iter


def test_sinc_accuracy_and_sparsity_match_tippings_rvm():
    """Tipping (2001): 100 points, noise 0.1 → RVM RMS ≈ 0.033 with 6.7 RVs on average.
    Defaults of the dissertation (max_iter=100, tol=1e-5), 10 noise draws."""
    errs, n_rv = [], []
    for seed in range(10):
        X, y = sinc_data(seed)
        m = RVM(gamma=GAMMA).fit(X, y)
        errs.append(rms(m))
        n_rv.append(len(m.relevance_vectors_))
    assert np.mean(errs) < 0.04 and max(errs) < 0.06, errs
    assert np.mean(n_rv) < 10 and max(n_rv) < 15, n_rv
    assert 0.08 < RVM(gamma=GAMMA).fit(*sinc_data(0)).beta_ ** -0.5 < 0.12  # the noise std, 0.1


def test_bounds_normalisation_is_a_rescaled_gamma():
    """On [-10, 10], standardising (σ = 20/√12) multiplies distances² by 12/400:
    γ_norm = 400 γ / 12."""
    X, y = sinc_data(seed=2)
    a = RVM(gamma=GAMMA).fit(X, y)
    b = RVM(gamma=400 * GAMMA / 12, bounds=([-10.0], [10.0])).fit(X, y)
    np.testing.assert_allclose(a.predict(X_TEST), b.predict(X_TEST), atol=1e-8)


def test_fit_is_deterministic(sinc_fit):
    X, y, m = sinc_fit
    m2 = RVM(gamma=GAMMA).fit(X, y)
    for name in ("relevance_vectors_", "coef_", "alpha_", "sigma_", "scores_"):
        np.testing.assert_array_equal(getattr(m, name), getattr(m2, name))
    assert m.beta_ == m2.beta_


def test_initial_basis_is_the_transfer_step(sinc_fit):
    X, y, first = sinc_fit
    Xb, tb = first.relevance_vectors_, first.predict(first.relevance_vectors_)
    X2, y2 = sinc_data(seed=9)
    # max_iter=0: the model is exactly the transferred bases, appended after the data
    m0 = RVM(gamma=GAMMA, max_iter=0).fit(X2, y2, initial_basis=Xb, initial_targets=tb)
    np.testing.assert_array_equal(m0.relevance_vectors_, Xb)
    np.testing.assert_array_equal(m0.relevance_indices_, np.arange(len(y2), len(y2) + len(Xb)))
    m = RVM(gamma=GAMMA).fit(X2, y2, initial_basis=Xb, initial_targets=tb)
    assert np.all(np.diff(m.scores_) >= -1e-9 * abs(m.scores_[-1]))
    assert rms(m) < 0.06
    with pytest.raises(ValueError, match="initial_targets"):
        RVM().fit(X2, y2, initial_basis=Xb)
    with pytest.raises(ValueError, match="initial_targets"):
        RVM().fit(X2, y2, initial_basis=Xb, initial_targets=tb[:-1])
    with pytest.raises(ValueError, match="initial_basis"):
        RVM().fit(X2, y2, initial_basis=np.zeros((2, 3)), initial_targets=np.zeros(2))


def test_kernel_instance_is_used_and_gamma_ignored():
    X, y = sinc_data(seed=6)
    a = RVM(kernel=RBFKernel(GAMMA), gamma=123.0, bounds=([5.0], [6.0])).fit(X, y)
    b = RVM(gamma=GAMMA).fit(X, y)
    np.testing.assert_array_equal(a.predict(X_TEST), b.predict(X_TEST))


def test_product_kernel_on_state_action_inputs():
    rng = np.random.default_rng(7)
    X = np.column_stack([rng.uniform(-1, 1, 200), rng.integers(0, 3, 200)])
    y = np.sin(3 * X[:, 0]) * (X[:, 1] - 1) + 0.05 * rng.standard_normal(200)
    kern = ProductKernel([RBFKernel(10.0 / 3, bounds=([-1.0], [1.0])), RBFKernel(10.0)], dims=[[0], [1]])
    m = RVM(kernel=kern).fit(X, y)
    truth = np.sin(3 * X[:, 0]) * (X[:, 1] - 1)
    assert np.sqrt(np.mean((m.predict(X) - truth) ** 2)) < 0.05
    assert len(m.relevance_vectors_) < 20


def test_predict_gradient_matches_finite_differences(sinc_fit):
    _, _, m = sinc_fit
    x = np.array([[-3.3], [0.4], [7.0]])
    h = 1e-6
    fd = (m.predict(x + h) - m.predict(x - h)) / (2 * h)
    np.testing.assert_allclose(m.predict_gradient(x)[:, 0], fd, rtol=1e-5, atol=1e-8)


# ---------------------------------------------------------------------------------------
# FixedBasisRVM (fRVM, section 6.2.1)
# ---------------------------------------------------------------------------------------
def test_fixed_basis_rvm_reproduces_a_converged_rvm():
    X, y = sinc_data(seed=0)
    rvm = RVM(gamma=GAMMA, max_iter=1000).fit(X, y)
    frvm = FixedBasisRVM(basis=rvm.relevance_vectors_, gamma=GAMMA, max_iter=200).fit(X, y)
    np.testing.assert_array_equal(frvm.relevance_vectors_, rvm.relevance_vectors_)
    assert np.max(np.abs(frvm.predict(X_TEST) - rvm.predict(X_TEST))) < 1e-3
    assert frvm.beta_ == pytest.approx(rvm.beta_, rel=1e-3)
    np.testing.assert_allclose(frvm.alpha_, rvm.alpha_, rtol=0.05)


def test_fixed_basis_switches_off_useless_bases_but_keeps_them():
    X, y = sinc_data(seed=1)
    basis = np.array([[-5.0], [0.0], [5.0], [0.05], [400.0]])  # 400 is far from all data
    m = FixedBasisRVM(basis=basis, gamma=GAMMA, bias=False, max_iter=300).fit(X, y)
    np.testing.assert_array_equal(m.relevance_vectors_, basis)
    assert m.coef_.shape == (5,) and m.alpha_.shape == (5,) and m.sigma_.shape == (5, 5)
    assert not m.active_[4] and m.coef_[4] == 0.0 and np.isinf(m.alpha_[4])
    assert np.all(m.sigma_[4] == 0.0)
    assert np.all(np.isfinite(m.predict(X_TEST)))


def test_fixed_basis_evidence_is_eq_2_12():
    X, y = sinc_data(seed=2)
    basis = np.linspace(-9, 9, 7)[:, None]  # "manually setting the seven fixed RVs" (fig 6.2)
    m = FixedBasisRVM(basis=basis, gamma=GAMMA, bias=False).fit(X, y)
    on = m.active_
    Phi = RBFKernel(GAMMA)(X, basis)[:, on]
    C = np.eye(len(y)) / m.beta_ + Phi @ np.diag(1 / m.alpha_[on]) @ Phi.T
    assert m.log_marginal_likelihood_ == pytest.approx(multivariate_normal(np.zeros(len(y)), C).logpdf(y), rel=1e-8)
    assert rms(m) < 0.1


def test_fixed_basis_without_a_basis_uses_the_training_inputs():
    X, y = sinc_data(n=40)
    m = FixedBasisRVM(gamma=GAMMA).fit(X, y)
    np.testing.assert_array_equal(m.relevance_vectors_, X)
    np.testing.assert_array_equal(m.predict(X_TEST), FixedBasisRVM(basis=X, gamma=GAMMA).fit(X, y).predict(X_TEST))
    with pytest.raises(ValueError, match="basis"):
        FixedBasisRVM(basis=np.zeros((3, 2))).fit(X, y)


# ---------------------------------------------------------------------------------------
# robustness: degenerate data fit gracefully
# ---------------------------------------------------------------------------------------
def _degenerate_cases():
    x = np.linspace(-10, 10, 40)[:, None]
    rng = np.random.default_rng(0)
    y = np.sinc(x[:, 0] / np.pi) + 0.1 * rng.standard_normal(40)
    return {
        "duplicates": (np.repeat(x, 3, axis=0), np.repeat(y, 3), GAMMA),
        "all_inputs_equal": (np.zeros((15, 2)), rng.standard_normal(15), GAMMA),
        "constant_target": (x, np.full(40, 2.5), GAMMA),
        "zero_target": (x, np.zeros(40), GAMMA),
        "one_sample": (x[:1], y[:1], GAMMA),
        "two_samples": (x[:2], y[:2], GAMMA),
        "huge_gamma": (x, y, 1e8),
        "tiny_gamma": (x, y, 1e-12),
        "tiny_targets": (x, 1e-9 * y, GAMMA),
        "huge_targets": (x, 1e9 * y, GAMMA),
    }


def _estimators(X, gamma, bias):
    return [
        RVM(gamma=gamma, bias=bias),
        FixedBasisRVM(basis=X[:: max(1, len(X) // 7)], gamma=gamma, bias=bias),
        OnlineRVM(buffer_size=4, gamma=gamma, bias=bias, tol=1e-3),
    ]


@pytest.mark.parametrize("case", sorted(_degenerate_cases()))
@pytest.mark.parametrize("bias", [False, True])
def test_degenerate_data_fit_without_errors_or_nan(case, bias):
    X, y, gamma = _degenerate_cases()[case]
    Xq = np.vstack([X[:5], X[:5] + 0.37, [[50.0] * X.shape[1]]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning (overflow, invalid value, ...)
        for est in _estimators(X, gamma, bias):
            est.fit(X, y)
            mean, std = est.predict(Xq, return_std=True)
            assert np.all(np.isfinite(mean)) and np.all(np.isfinite(std)) and np.all(std > 0), type(est).__name__
            assert np.isfinite(est.beta_) and est.beta_ > 0
            assert np.all(np.isfinite(est.coef_)) and np.all(np.isfinite(est.sigma_))
        mo = MultiOutputRVM(gamma=gamma, bias=bias).fit(X, np.column_stack([y, -y]))
        assert np.all(np.isfinite(mo.predict(Xq)))


def test_degenerate_cases_give_honest_models():
    cases = _degenerate_cases()
    X, y, g = cases["zero_target"]
    m = RVM(gamma=g).fit(X, y)
    assert len(m.relevance_vectors_) == 0 and np.all(m.predict(X) == 0)  # nothing to explain
    X, y, g = cases["constant_target"]
    m = RVM(gamma=g, bias=True).fit(X, y)
    assert len(m.relevance_vectors_) == 0 and m.intercept_ == pytest.approx(2.5)  # the bias alone
    X, y, g = cases["tiny_gamma"]
    m = RVM(gamma=g).fit(X, y)
    assert len(m.relevance_vectors_) == 1  # all columns equal: one basis, the rest collinear
    assert m.beta_ ** -0.5 == pytest.approx(np.sqrt(np.mean((y - m.predict(X)) ** 2)), rel=0.1)
    X, y, g = cases["all_inputs_equal"]
    m = RVM(gamma=g).fit(X, y)
    assert m.beta_ ** -0.5 == pytest.approx(np.std(y), rel=0.25)  # noise = the spread of y


# ---------------------------------------------------------------------------------------
# input validation: one-line ValueErrors
# ---------------------------------------------------------------------------------------
def _bad_inputs():
    X, y = np.linspace(0, 1, 10)[:, None], np.linspace(0, 1, 10)
    Xnan, ynan, Xinf = X.copy(), y.copy(), X.copy()
    Xnan[3, 0], ynan[2], Xinf[1, 0] = np.nan, np.nan, np.inf
    return {
        "X_nan": (Xnan, y, "Input X contains NaN"),
        "X_inf": (Xinf, y, "Input X contains infinity"),
        "y_nan": (X, ynan, "Input y contains NaN"),
        "y_inf": (X, np.where(y > 0.5, np.inf, y), "Input y contains infinity"),
        "short_y": (X, y[:-1], "y has 9 rows but X has 10"),
        "y_2d": (X, np.column_stack([y, y]), "y should be a 1d array"),
        "X_1d": (X[:, 0], y, "Expected 2D array, got 1D array"),
        "X_3d": (X[:, :, None], y, "Found array with dim 3"),
        "X_empty": (np.zeros((0, 1)), np.zeros(0), "0 sample(s)"),
        "X_no_features": (np.zeros((10, 0)), y, "0 feature"),
        "X_strings": (np.array([["a"]] * 10), y, "could not convert string to float"),
    }


@pytest.mark.parametrize("case", sorted(_bad_inputs()))
@pytest.mark.parametrize("cls", [RVM, FixedBasisRVM, OnlineRVM])
def test_bad_inputs_raise_one_line_value_errors(cls, case):
    X, y, msg = _bad_inputs()[case]
    est = cls(basis=np.zeros((2, 1))) if cls is FixedBasisRVM else cls()
    with pytest.raises(ValueError) as err:
        est.fit(X, y)
    assert msg in str(err.value) and "\n" not in str(err.value)


def test_predict_validates_too(sinc_fit):
    _, _, m = sinc_fit
    with pytest.raises(ValueError, match="X has 2 features, but RVM is expecting 1"):
        m.predict(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="Input X contains NaN"):
        m.predict(np.array([[np.nan]]))
    with pytest.raises(ValueError, match="Expected 2D array"):
        m.predict(np.zeros(3))
    with pytest.raises(NotFittedError):
        RVM().predict(np.zeros((1, 1)))


@pytest.mark.parametrize(
    "params, name",
    [({"max_iter": -1}, "max_iter"), ({"tol": -1.0}, "tol"), ({"bias": "yes"}, "bias"), ({"gamma": 0.0}, "gamma"),
     ({"beta_init": -2.0}, "beta_init"), ({"kernel": "linear"}, "kernel"), ({"n_init": 0}, "n_init"),
     ({"n_init": 2.5}, "n_init")],
)
def test_bad_hyperparameters_are_named(params, name):
    with pytest.raises(ValueError, match=name):
        RVM(**params).fit(*sinc_data(n=10))


# ---------------------------------------------------------------------------------------
# scikit-learn conventions and snapshots
# ---------------------------------------------------------------------------------------
def test_get_set_params_and_clone():
    m = RVM(gamma=0.3, bias=True, max_iter=50)
    assert m.get_params()["gamma"] == 0.3 and m.get_params()["max_iter"] == 50
    m.set_params(gamma=0.1)
    c = clone(m)
    assert c.get_params() == m.get_params() and not hasattr(c, "beta_")
    deep = RVM(kernel=RBFKernel(0.5)).get_params(deep=True)
    assert deep["kernel__gamma"] == 0.5
    # a fitted model keeps its kernel even if the parameters change afterwards
    X, y = sinc_data(seed=8)
    m.fit(X, y)
    before = m.predict(X_TEST)
    m.set_params(gamma=5.0)
    np.testing.assert_array_equal(m.predict(X_TEST), before)


@pytest.mark.parametrize("make", [
    lambda: RVM(gamma=GAMMA, bias=True),
    lambda: RVM(kernel=ProductKernel([RBFKernel(GAMMA, bounds=([-10.0], [10.0]))], dims=[[0]])),
    lambda: FixedBasisRVM(basis=np.linspace(-9, 9, 7)[:, None], gamma=GAMMA, bias=True),
])
def test_npz_snapshot_round_trip(tmp_path, make):
    X, y = sinc_data(seed=10)
    m = make().fit(X, y)
    path = tmp_path / "rvm.npz"
    m.save_npz(path)
    with np.load(path, allow_pickle=False) as z:  # plain arrays + JSON, no pickle
        params = json.loads(str(z["__params__"]))
        assert all(z[k].dtype != object for k in z.files)
    assert params["max_iter"] == m.max_iter
    back = type(m).load_npz(path)
    mean, std = m.predict(X_TEST, return_std=True)
    mean2, std2 = back.predict(X_TEST, return_std=True)
    np.testing.assert_array_equal(mean, mean2)
    np.testing.assert_array_equal(std, std2)
    assert back.get_params(deep=False).keys() == m.get_params(deep=False).keys()
    save_npz(m, tmp_path / "again.npz")
    np.testing.assert_array_equal(load_npz(tmp_path / "again.npz").predict(X_TEST), mean)
    with pytest.raises(ValueError, match="snapshot"):
        OnlineRVM.load_npz(path)


# ---------------------------------------------------------------------------------------
# speed paths compute what the plain numpy code computes, bit for bit
# ---------------------------------------------------------------------------------------
def test_single_threaded_blas_restores_thread_counts():
    from threadpoolctl import threadpool_info

    from sbrl.fa._base import single_threaded_blas

    before = [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]
    with single_threaded_blas():
        with single_threaded_blas():
            assert all(lib["num_threads"] == 1 for lib in threadpool_info() if lib["user_api"] == "blas")
    assert [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"] == before


def test_predict_leaves_the_estimator_unchanged_and_follows_refits(sinc_fit):
    X, y, m = sinc_fit
    state = dict(m.__dict__)
    m.predict(X[:2])
    assert m.__dict__.keys() == state.keys() and all(m.__dict__[k] is v for k, v in state.items())
    other = RVM(gamma=GAMMA).fit(X, y)
    before = other.predict(X_TEST)
    other.fit(X, -y)  # new relevance vectors: cached normalised ones must not be reused
    np.testing.assert_allclose(other.predict(X_TEST), -before, atol=1e-9)


# ---------------------------------------------------------------------------------------
# the near-duplicate guard and the bias
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("limit", [0.5, 0.9])
def test_no_two_kernel_bases_are_more_aligned_than_max_cosine(limit):
    X, y = sinc_data(seed=6)
    for est in (RVM(gamma=0.01, max_cosine=limit), OnlineRVM(gamma=0.1, buffer_size=10, max_cosine=limit)):
        est.fit(X, y)
        Phi = RBFKernel(0.01)(X, est.relevance_vectors_) if isinstance(est, RVM) else est.gram_[:, np.isfinite(est.stored_alpha_)]
        Phi = Phi / np.linalg.norm(Phi, axis=0)
        cos = np.abs(Phi.T @ Phi)[np.triu_indices(Phi.shape[1], 1)]
        assert len(est.relevance_vectors_) >= 1 and (cos.size == 0 or cos.max() <= limit)


def test_the_tracked_alignments_are_those_of_the_bases_in_the_model():
    """After many deletes (each recomputes only the alignments the deleted basis attained),
    every candidate's tracked largest cosine equals its largest cosine with a basis in the
    model, recomputed from the design."""
    from sklearn.datasets import make_friedman1

    X, y = make_friedman1(300, noise=1.0, random_state=3)
    X = (X - X.mean(0)) / X.std(0)
    Phi, exempt = design_matrix(RBFKernel(0.05)(X, X), True)
    st = SparseBayesState(Phi, y, 1.0 / (0.01 * np.var(y)), exempt=exempt)
    maximise_evidence([st], max_iter=100000, tol=1e-5)
    assert st.diagnostics["deletes"] >= 20
    unit = Phi / np.linalg.norm(Phi, axis=0)
    expected = np.abs(unit.T @ unit[:, st.active]).max(axis=1)
    assert np.allclose(st.maxcos, expected, rtol=0, atol=1e-12)


def test_the_bias_is_never_blocked_by_a_wide_kernel():
    """γ = 1e-4 on x in [−10, 10]: every kernel column has a cosine of 0.99993 with the bias
    column, above max_cosine = 0.999, yet the bias enters the model."""
    X, y = sinc_data(seed=7)
    K = RBFKernel(1e-4)(X)
    assert np.min(K.sum(0) / np.linalg.norm(K, axis=0) / np.sqrt(len(X))) > 0.999
    m = RVM(gamma=1e-4, max_cosine=REFERENCE_MAX_COSINE).fit(X, y + 5.0)
    assert np.isfinite(m.intercept_alpha_) and len(m.relevance_vectors_) >= 1


def test_fixed_basis_switches_off_a_near_duplicate_basis():
    X, y = sinc_data(seed=8)
    basis = np.array([[-5.0], [0.0], [1e-4], [5.0]])  # the third duplicates the second
    m = FixedBasisRVM(basis=basis, gamma=GAMMA, max_cosine=REFERENCE_MAX_COSINE).fit(X, y)
    assert m.active_.tolist() == [True, True, False, True]
    assert FixedBasisRVM(basis=basis, gamma=GAMMA, max_cosine=1.0).fit(X, y).active_[2]
    # the default refuses copies equal to rounding only (1 − 1e-9)
    copies = np.array([[-5.0], [0.0], [0.0], [5.0]])
    assert FixedBasisRVM(basis=copies, gamma=GAMMA).fit(X, y).active_.tolist() == [True, True, False, True]


def friedman3(seed):
    """Friedman #3 as the benchmark draws it: 240 points, noise sd 0.1, standardised inputs."""
    from sklearn.datasets import make_friedman3

    X, y = make_friedman3(240, noise=0.1, random_state=seed)
    return (X - X.mean(0)) / X.std(0), y


def independent_evidence(m, X, y, gamma):
    """L of a fitted RVM's RVs, α and β on the raw RBF design (QR form), bias column when
    the bias is in the model."""
    Phi, alpha = RBFKernel(gamma)(X, m.relevance_vectors_), m.alpha_
    if np.isfinite(m.intercept_alpha_):
        Phi, alpha = np.hstack([Phi, np.ones((len(y), 1))]), np.append(alpha, m.intercept_alpha_)
    return core.log_evidence_direct(Phi, y, alpha, m.beta_)


def test_the_reported_evidence_is_that_of_the_fitted_rvs_on_a_near_collinear_model():
    """Friedman #3 (standardised inputs, a wide kernel: cond(Σ⁻¹) ≈ 5e8): the reported L is
    the least-squares evaluation on the raw design of the fitted RVs, α and β, to rounding —
    the tracked L, whose β²‖z‖² cancels βtᵀt, is off there in the 8th digit."""
    X, y = friedman3(74)
    m = RVM(gamma=0.0464).fit(X, y)
    assert m.log_marginal_likelihood_ == pytest.approx(independent_evidence(m, X, y, 0.0464), rel=1e-10)
    assert m.scores_[-1] == pytest.approx(m.log_marginal_likelihood_, rel=1e-6)


def test_extra_starts_follow_the_first_adds_ranking():
    """Start 1 is the paper's initialisation (the empty model); start k begins from the
    candidate with the k-th largest normalised |φᵀt|, never from a transfer basis."""
    from sbrl.fa.rvm import _extra_starts

    Phin = np.array([[1.0, 0.0, 0.6, 0.0], [0.0, 1.0, 0.8, 0.0], [0.0, 0.0, 0.0, 1.0]])
    y = np.array([1.0, -3.0, 0.5])  # |φᵀt| = 1, 3, 1.8, 0.5
    usable = np.array([True, True, True, True])
    assert _extra_starts(Phin, y, usable, range(0), 4) == [[], [2], [0], [3]]
    assert _extra_starts(Phin, y, usable, range(0), 9) == [[], [2], [0], [3]]  # no more candidates
    assert _extra_starts(Phin, y, usable, range(2, 3), 3) == [[], [0], [3]]  # 2: a transfer basis
    usable[0] = False
    assert _extra_starts(Phin, y, usable, range(0), 3) == [[], [2], [3]]


def test_several_starts_keep_the_highest_evidence():
    """Friedman #3 at a wide kernel, where the one-basis-at-a-time path ends in different
    local maxima from different first bases: n_init=5 keeps the best of five fits, the first
    of which is the default fit bit for bit, and reports that fit's own evidence."""
    X, y = friedman3(3)
    one = RVM(gamma=0.1).fit(X, y)
    five = RVM(gamma=0.1, n_init=5).fit(X, y)
    assert five.init_evidences_.shape == (5,) and one.init_evidences_.shape == (1,)
    assert five.init_evidences_[0] == one.log_marginal_likelihood_
    assert five.log_marginal_likelihood_ == five.init_evidences_.max()
    assert np.ptp(five.init_evidences_) > 1e-3  # the starts do reach different maxima here
    assert five.log_marginal_likelihood_ == pytest.approx(independent_evidence(five, X, y, 0.1), rel=1e-10)
    again = RVM(gamma=0.1, n_init=5).fit(X, y)
    assert np.array_equal(again.init_evidences_, five.init_evidences_)
    assert np.array_equal(again.coef_, five.coef_)


def test_several_starts_with_a_transfer_basis(sinc_fit):
    X, y, _ = sinc_fit
    m = RVM(gamma=GAMMA, n_init=3).fit(X[::2], y[::2], initial_basis=X[1:4:2], initial_targets=y[1:4:2])
    assert m.init_evidences_.shape == (3,) and m.converged_
    assert m.log_marginal_likelihood_ == m.init_evidences_.max()


def test_a_fit_stopped_by_max_iter_warns_and_says_so():
    X, y = sinc_data(seed=9)
    with pytest.warns(ConvergenceWarning, match="max_iter=5"):
        m = RVM(gamma=GAMMA, max_iter=5).fit(X, y)
    assert not m.converged_ and m.n_iter_ == 5
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        assert RVM(gamma=GAMMA).fit(X, y).converged_  # the library default converges
    with pytest.warns(ConvergenceWarning):
        FixedBasisRVM(basis=X[::10], gamma=GAMMA, max_iter=1).fit(X, y)


@pytest.mark.parametrize("schedule", ["converged", "reference"])
def test_both_beta_schedules_converge_to_a_fixed_point_of_eq_2_14(schedule):
    X, y = sinc_data(seed=10)
    m = RVM(gamma=GAMMA, beta_schedule=schedule).fit(X, y)
    Phi = design(m, X)
    alpha = np.append(m.alpha_, m.intercept_alpha_)
    on = np.isfinite(alpha)
    gamma = 1.0 - alpha[on] * np.diag(m.sigma_)[on]
    resid = y - Phi[:, on] @ np.append(m.coef_, m.intercept_)[on]
    assert m.converged_ and m.beta_ == pytest.approx((len(y) - gamma.sum()) / (resid @ resid), rel=1e-3)
    with pytest.raises(ValueError, match="beta_schedule"):
        RVM(beta_schedule="sometimes").fit(X, y)


_REPRO = """
import hashlib, numpy as np
from sklearn.datasets import make_friedman1
from sbrl.fa import RVM, OnlineRVM
X, y = make_friedman1(400, noise=1.0, random_state=0)
X = (X - X.mean(0)) / X.std(0)
h = hashlib.sha256(RVM(gamma=0.05).fit(X, y).predict(X).tobytes())
o = OnlineRVM(gamma=0.05, buffer_size=10)
for i in range(150):
    o.partial_fit(X[i:i + 1], y[i:i + 1], refresh_targets=True)
h.update(o.predict(X).tobytes())
print(h.hexdigest())
"""


def test_fits_are_bit_for_bit_reproducible_across_processes():
    """Same data, same fit, in fresh processes with the machine's default BLAS threads."""
    import subprocess
    import sys

    runs = {subprocess.run([sys.executable, "-c", _REPRO], capture_output=True, text=True, check=True).stdout
            for _ in range(3)}
    assert len(runs) == 1, runs


def test_a_jittered_factorisation_warns():
    H = np.array([[1.0, 1.0], [1.0, 1.0 - 1e-13]])  # numerically indefinite
    with pytest.warns(core.JitterWarning, match="jitter"):
        U = core.cholesky_upper(H)
    assert np.all(np.isfinite(U)) and np.all(np.diag(U) > 0)


# The factorisation kernels of the sequential algorithm are written for speed (rows instead of
# columns, several sums side by side), each sum in the textbook loop's order. Compiled with
# the same flags they give the plain loop's bits wherever the compiler fuses (or does not
# fuse) multiply-adds alike in both, as on every machine this project has run on; what is
# asserted is the bound any two such evaluations meet: each entry within FACTOR_ULP·M ulp of
# the scale of its row of terms (a sum of M products, one rounding each, fused or not).
FACTOR_ULP = 4
_plain = numba.njit(fastmath={"contract"})


@_plain
def _plain_cholesky(H, M, R):
    for j in range(M):
        s = H[j, j]
        for k in range(j):
            s -= R[k, j] * R[k, j]
        if not s > 0.0:
            return False
        d = np.sqrt(s)
        R[j, j] = d
        for i in range(j + 1, M):
            s = H[j, i]
            for k in range(j):
                s -= R[k, j] * R[k, i]
            R[j, i] = s / d
        for i in range(j):
            R[j, i] = 0.0
    return True


@_plain
def _plain_inverse_and_sigma(R, M):
    Ri = np.zeros((M, M))
    for j in range(M):
        Ri[j, j] = 1.0 / R[j, j]
        for i in range(j - 1, -1, -1):
            s = 0.0
            for k in range(i + 1, j + 1):
                s += R[i, k] * Ri[k, j]
            Ri[i, j] = -s / R[i, i]
    Sig = np.zeros((M, M))
    for i in range(M):
        for j in range(i, M):
            s = 0.0
            for k in range(j, M):
                s += Ri[i, k] * Ri[j, k]
            Sig[i, j] = s
            Sig[j, i] = s
    return Ri, Sig


@_plain
def _plain_matvec(A, M, x, out):
    for k in range(M):
        s = 0.0
        for l in range(M):
            s += A[k, l] * x[l]
        out[k] = s


@pytest.mark.parametrize("M", [0, 1, 2, 3, 4, 5, 7, 8, 13, 40])
def test_factorisation_kernels_are_the_plain_loops_to_rounding(M):
    from sbrl.fa import sequential as sq

    rng = np.random.default_rng(M)
    A = rng.standard_normal((M + 3, M))
    H = A.T @ A + np.diag(rng.uniform(0.01, 1.0, M))
    cap = M + 2  # the state's arrays are larger than the model
    R, R_plain = np.full((cap, cap), np.nan), np.full((cap, cap), np.nan)
    assert sq._cholesky(H, M, R) and _plain_cholesky(H, M, R_plain)
    n = FACTOR_ULP * max(M, 1)
    # R_ji = (H_ji − Σ_k R_kj R_ki) / R_jj: its terms sum to at most sqrt(H_jj H_ii) in absolute
    # value (Cauchy–Schwarz, Σ_k R_ki² ≤ H_ii), divided by the pivot R_jj
    root = np.sqrt(np.diag(H))
    scale = np.outer(root, root) / np.diag(R_plain[:M, :M])[:, None]
    assert_sum_close(R[:M, :M], R_plain[:M, :M], scale, n, "Cholesky factor")
    R = R_plain  # each kernel from the same input: what is compared is the kernel, not its input's rounding
    Ri_plain, Sig_plain = _plain_inverse_and_sigma(R[:M, :M].copy(), M)
    RiT = sq._inverse_transposed(R, M)
    # R⁻¹'s column j is a back substitution: its rounding scales with |R⁻¹| |R| |R⁻¹|
    absRi = np.abs(Ri_plain)
    assert_sum_close(RiT.T, Ri_plain, absRi @ np.abs(R[:M, :M]) @ absRi, n, "R⁻¹")
    Sig = np.zeros((cap, cap))
    Ri = np.ascontiguousarray(Ri_plain)
    for i in range(M):
        sq._sym_row(Ri, M, i, Sig)
    assert_sum_close(Sig[:M, :M], Sig_plain, absRi @ absRi.T, n, "Σ = R⁻¹R⁻ᵀ")
    S = rng.standard_normal((cap, cap))
    x = rng.standard_normal(cap)
    out, out_plain = np.zeros(cap), np.zeros(cap)
    sq._matvec(S, M, x, out)
    _plain_matvec(S, M, x, out_plain)
    assert_sum_close(out, out_plain, np.abs(S[:, :M]) @ np.abs(x[:M]) if M else np.zeros(cap), n, "S x")
    if M >= 2:  # a pivot that is not positive is reported, as before
        H_bad = H.copy()
        H_bad[M - 1, M - 1] = -1.0
        assert not sq._cholesky(H_bad, M, R) and not _plain_cholesky(H_bad, M, R_plain)


def test_the_compiled_noise_statistics_are_numpys_sums():
    """posterior's compiled sums (used inside the online RVM's compiled step) follow numpy's
    pairwise summation (the same bits on IEEE machines, as numpy sums today); any two
    summation orders of n terms are within (n − 1)·ε·Σ|terms| of each other (Higham's bound),
    which is what is asserted. The β limits and start are the formulas on those sums."""
    from sbrl.fa import posterior as P

    rng = np.random.default_rng(5)
    for n in list(range(0, 300)) + [511, 1000, 4097, 20001]:
        a = rng.standard_normal((n, 2)) * 10.0 ** rng.uniform(-3, 3, (n, 2)) + rng.uniform(-5, 5)
        col = a[:, 1]  # strided
        ulps = max(n - 1, 1)
        assert_sum_close(P._pairwise_sum(np.ascontiguousarray(col), 0, n), np.add.reduce(col),
                         np.add.reduce(np.abs(col)), ulps, f"the sum of {n}")
        if n == 0:
            continue
        m = np.add.reduce(col) / n
        ms, var = np.add.reduce(col * col) / n, np.add.reduce((col - m) * (col - m)) / n
        got_ms, got_var = P.mean_square_and_var(col)
        assert_sum_close(got_ms, ms, ms, ulps + 1, "mean square")
        # the variance's terms carry the mean's own rounding: 2·|m − m̂|·Σ|x − m|/n more
        assert_sum_close(got_var, var, var + 2 * np.abs(col - m).mean() * (np.abs(col).mean() + abs(m)),
                         3 * ulps + 3, "variance")
        var_cap = max(var, 1e-12 * max(1.0, ms))
        lo, hi = P.beta_limits(col)
        assert lo == pytest.approx(P.BETA_MIN_FACTOR / max(ms, var_cap, 1e-12), rel=4 * ulps * np.finfo(float).eps)
        assert hi == pytest.approx(P.BETA_MAX_FACTOR / var_cap, rel=4 * ulps * np.finfo(float).eps)
        assert P.initial_beta(col) == pytest.approx(
            1.0 / (0.01 * (var if var > 1e-12 * max(1.0, ms) else ms)), rel=4 * ulps * np.finfo(float).eps)
    assert P.mean_square_and_var(np.zeros(0)) == (0.0, 0.0) and P.initial_beta([0.0]) == 100.0