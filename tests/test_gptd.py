"""Tests of online sparse GPTD (Engel, Mannor & Meir 2003, 2005) against closed forms."""

import numpy as np
import pytest
from scipy.linalg import block_diag

from sbrl.fa.gptd import GPTD, rbf_kernel

METHODS = ["deterministic", "monte_carlo"]


def batch_gptd(episodes, kern, discount, sigma0, method):
    """Engel's exact posterior: α = Hᵀ(HKHᵀ + Σ)⁻¹r, C = Hᵀ(HKHᵀ + Σ)⁻¹H, on all visits."""
    P, Hs, Ss, rs = [], [], [], []
    for X, R, terminal in episodes:
        T = len(R)
        n_pts = T if terminal else T + 1  # a terminal state has value 0: not a GP variable
        H = np.zeros((T, n_pts))
        for t in range(T):
            H[t, t] = 1.0
            if not (terminal and t == T - 1):
                H[t, t + 1] = -discount
        P.append(X[:n_pts])
        Hs.append(H)
        rs.append(R)
        Ss.append(sigma0 ** 2 * (H @ H.T if method == "monte_carlo" else np.eye(T)))
    P = np.vstack(P)
    H, S, r = block_diag(*Hs), block_diag(*Ss), np.concatenate(rs)
    Q = np.linalg.inv(H @ kern(P, P) @ H.T + S)
    return P, H.T @ Q @ r, H.T @ Q @ H


def chain_episodes():
    """A tiny deterministic chain: states 0..5, always step right, 5 is terminal, reward −1
    per step (0 on reaching the goal); some episodes are cut off (not terminal)."""
    eps = []
    for start, length, terminal in [(0, 5, True), (2, 3, True), (1, 2, False), (3, 2, True)]:
        X = np.arange(start, start + length + 1, dtype=float)[:, None]
        R = -np.ones(length)
        if terminal:
            R[-1] = 0.0
        eps.append((X, R, terminal))
    return eps


def random_walk_episodes(seed, n_episodes=4, T=12, d=2, scale=0.3):
    rng = np.random.default_rng(seed)
    eps = []
    for i in range(n_episodes):
        X = np.cumsum(rng.normal(scale=scale, size=(T + 1, d)), axis=0)
        R = rng.normal(size=T)
        eps.append((X, R, i % 2 == 0))
    return eps


def _compare(model, episodes, kern, discount, sigma0, method, Xt):
    P, alpha, C = batch_gptd(episodes, kern, discount, sigma0, method)
    kx = kern(Xt, P)
    mean_b = kx @ alpha
    var_b = np.diag(kern(Xt, Xt)) - np.einsum("ij,jk,ik->i", kx, C, kx)
    mean, std = model.predict(Xt, return_std=True)
    np.testing.assert_allclose(mean, mean_b, atol=1e-8)
    np.testing.assert_allclose(std ** 2, var_b, atol=1e-8)


@pytest.mark.parametrize("method", METHODS)
def test_nu_zero_equals_batch_gptd_on_a_chain(method):
    discount, sigma0 = 0.9, 0.3
    model = GPTD(gamma=0.5, nu=0.0, sigma0=sigma0, discount=discount, method=method)
    episodes = chain_episodes()
    for X, R, terminal in episodes:
        model.update_episode(X, R, terminal)
    assert model.n_bases_ == 5  # states 0..4; revisits are represented exactly
    kern = lambda A, B: rbf_kernel(A, B, 0.5)
    _compare(model, episodes, kern, discount, sigma0, method, np.linspace(-1, 6, 15)[:, None])


@pytest.mark.parametrize("method", METHODS)
def test_nu_zero_equals_batch_gptd_continuous_inputs_with_bounds(method):
    discount, sigma0, gamma = 0.95, 0.5, 12.0  # Gram matrix condition number ~1e9
    lower, upper = np.array([-3.0, -2.0]), np.array([3.0, 4.0])
    model = GPTD(gamma=gamma, bounds=(lower, upper), nu=0.0, sigma0=sigma0,
                 discount=discount, method=method, signal_std=2.0)
    episodes = random_walk_episodes(seed=1, scale=1.0)
    for X, R, terminal in episodes:  # transition by transition, as an agent would
        model.start_episode()
        for t in range(len(R)):
            model.update(X[t], R[t], X[t + 1], terminal=terminal and t == len(R) - 1)
    kern = lambda A, B: rbf_kernel(A, B, gamma, lower, upper, signal_std=2.0)
    Xt = np.random.default_rng(2).normal(size=(20, 2))
    _compare(model, episodes, kern, discount, sigma0, method, Xt)
    assert model.n_updates_ == sum(len(R) for _, R, _ in episodes)
    # every (distinct, non-terminal) visited input is in the dictionary: no sparsification
    assert model.n_bases_ == sum(len(R) + (not term) for _, R, term in episodes)


def test_monte_carlo_on_a_terminal_episode_is_gp_regression_on_returns():
    # With a terminal episode H is square and invertible, so MC-GPTD's posterior is GP
    # regression of the discounted returns G_t = Σ_k γ^k r_{t+k} with noise σ0² I.
    rng = np.random.default_rng(3)
    X = rng.uniform(-1, 1, size=(9, 1))
    R = rng.normal(size=8)
    discount, sigma0 = 0.8, 0.2
    model = GPTD(gamma=2.0, nu=0.0, sigma0=sigma0, discount=discount,
                 method="monte_carlo").update_episode(X, R, terminal=True)
    G = np.array([sum(discount ** k * R[t + k] for k in range(8 - t)) for t in range(8)])
    P = X[:8]
    K = rbf_kernel(P, P, 2.0)
    Xt = np.linspace(-1, 1, 7)[:, None]
    kx = rbf_kernel(Xt, P, 2.0)
    A = np.linalg.inv(K + sigma0 ** 2 * np.eye(8))
    mean, std = model.predict(Xt, return_std=True)
    np.testing.assert_allclose(mean, kx @ A @ G, atol=1e-8)
    np.testing.assert_allclose(std ** 2, 1 - np.einsum("ij,jk,ik->i", kx, A, kx), atol=1e-8)


def test_custom_kernel_callable():
    kern = lambda A, B: (1.0 + A @ B.T) ** 2  # polynomial kernel
    model = GPTD(kernel=kern, nu=0.0, sigma0=0.4, discount=0.9)
    episodes = random_walk_episodes(seed=4, n_episodes=2, T=6, d=1)
    for X, R, terminal in episodes:
        model.update_episode(X, R, terminal)
    assert model.n_bases_ == 3  # the quadratic feature space has dimension 3
    _compare(model, episodes, kern, 0.9, 0.4, "deterministic",
             np.linspace(-1, 1, 5)[:, None])


@pytest.mark.parametrize("method", METHODS)
def test_ald_keeps_dictionary_small_and_every_input_within_nu(method):
    rng = np.random.default_rng(5)
    nu = 0.05
    gamma = 1.0 / 3.0  # on [-1, 1]² the standardised distance² is 3·d²: γ = 1 on raw inputs
    model = GPTD(gamma=gamma, bounds=([-1, -1], [1, 1]), nu=nu, sigma0=0.1, method=method)
    seen = []
    for _ in range(10):
        X = np.clip(np.cumsum(rng.normal(scale=0.1, size=(41, 2)), axis=0), -1, 1)
        model.update_episode(X, rng.normal(size=40), terminal=True)
        seen.append(X[:-1])  # the terminal state is not a GP input
        seen_all = np.vstack(seen)
        # After an input is processed its ALD residual δ is ≤ ν, and stays so (the
        # dictionary only grows).
        assert np.all(model.ald_delta(seen_all) <= nu + 1e-10)
    assert model.n_bases_ < 0.2 * len(seen_all)
    # The dictionary's own residuals are zero, and K̃⁻¹ is the inverse of its Gram matrix.
    np.testing.assert_allclose(model.ald_delta(model.dictionary_), 0, atol=1e-8)
    K = rbf_kernel(model.dictionary_, model.dictionary_, gamma, [-1, -1], [1, 1])
    np.testing.assert_allclose(model.K_inv_ @ K, np.eye(model.n_bases_), atol=1e-6)
    assert model.alpha_.shape == (model.n_bases_,)
    assert model.C_.shape == (model.n_bases_, model.n_bases_)


def test_larger_nu_means_fewer_bases():
    rng = np.random.default_rng(6)
    X = rng.uniform(-1, 1, size=(201, 2))
    R = rng.normal(size=200)
    sizes = [GPTD(gamma=3.0, nu=nu).update_episode(X, R, True).n_bases_
             for nu in (1e-4, 1e-2, 0.3)]
    assert sizes[0] > sizes[1] > sizes[2] >= 1


def test_terminal_transition_learns_the_reward_as_value():
    # One state, one terminal transition with reward 1: V(x) posterior mean
    # k/(k + σ0²) · 1 (GP regression of the single return).
    model = GPTD(gamma=1.0, nu=0.0, sigma0=0.5, discount=0.99)
    model.update([0.0], 1.0, None, terminal=True)
    assert model.predict([[0.0]])[0] == pytest.approx(1.0 / (1.0 + 0.25))
    # The episode has ended: a new, unrelated start state is accepted.
    model.update([3.0], 0.0, [4.0])


def test_episode_continuity_is_checked():
    model = GPTD(nu=0.0)
    model.update([0.0], 1.0, [1.0])
    with pytest.raises(ValueError, match="previous x_next"):
        model.update([5.0], 1.0, [6.0])
    model.start_episode()
    model.update([5.0], 1.0, [6.0])


def test_value_of_a_deterministic_chain_is_learned():
    # Chain 0 → 1 → … → 10 (terminal), reward −1 per step, γ = 1: V(s) = −(10 − s).
    model = GPTD(gamma=0.05, nu=1e-6, sigma0=0.01, discount=1.0, signal_std=10.0)
    X = np.arange(11, dtype=float)[:, None]
    for _ in range(3):
        model.update_episode(X, -np.ones(10), terminal=True)
    np.testing.assert_allclose(model.predict(X[:-1]), -(10 - X[:-1, 0]), atol=0.05)


def test_eta_convergence_flag():
    X = np.arange(6, dtype=float)[:, None]
    model = GPTD(gamma=0.5, nu=0.0, sigma0=0.1, eta=1e-3)
    model.update_episode(X, -np.ones(5), terminal=True)
    assert not model.converged_
    for _ in range(200):
        model.update_episode(X, -np.ones(5), terminal=True)
        if model.converged_:
            break
    assert model.converged_ and model.alpha_change_ < 1e-3


def test_predict_without_data_is_the_prior():
    mean, std = GPTD(signal_std=3.0).predict(np.zeros((4, 2)), return_std=True)
    np.testing.assert_array_equal(mean, 0)
    np.testing.assert_allclose(std, 3.0)


@pytest.mark.parametrize("kw, name", [
    (dict(gamma=0.0), "gamma"), (dict(nu=-0.1), "nu"), (dict(sigma0=0.0), "sigma0"),
    (dict(discount=1.5), "discount"), (dict(method="td"), "method"),
    (dict(signal_std=-1.0), "signal_std"), (dict(eta=0.0), "eta"),
    (dict(kernel="rbf"), "kernel"), (dict(bounds=([1.0], [1.0])), "bounds"),
])
def test_bad_hyperparameters_raise(kw, name):
    with pytest.raises(ValueError, match=name):
        GPTD(**kw).update([0.0], 0.0, [1.0])


def test_save_load_roundtrip_and_continue(tmp_path):
    episodes = random_walk_episodes(seed=8, n_episodes=3, T=10, d=2, scale=1.0)
    a = GPTD(gamma=2.0, bounds=([-4, -4], [4, 4]), nu=1e-3, sigma0=0.3, eta=1e-2,
             method="monte_carlo")
    for X, R, terminal in episodes[:2]:
        a.update_episode(X, R, terminal)
    a.save_npz(tmp_path / "gptd.npz")
    b = GPTD.load_npz(tmp_path / "gptd.npz")
    assert b.get_params()["method"] == "monte_carlo" and b.n_bases_ == a.n_bases_
    Xt = np.random.default_rng(0).normal(size=(10, 2))
    for m1, m2 in zip(a.predict(Xt, return_std=True), b.predict(Xt, return_std=True)):
        np.testing.assert_array_equal(m1, m2)
    X, R, terminal = episodes[2]
    a.update_episode(X, R, terminal)
    b.update_episode(X, R, terminal)
    np.testing.assert_allclose(a.predict(Xt), b.predict(Xt), atol=1e-12)
    with pytest.raises(ValueError, match="kernel"):
        GPTD(kernel=lambda A, B: A @ B.T).save_npz(tmp_path / "bad.npz")


def test_kernel_cache_follows_reassigned_parameters_and_config_bounds():
    """The RBF is built once per (γ, bounds) objects; bounds from a config (OmegaConf
    lists) give the same bits as plain lists."""
    from omegaconf import OmegaConf

    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, size=(30, 2))
    bounds = [[-1.0, -1.0], [1.0, 1.0]]
    rewards = rng.normal(size=29)
    fits = [GPTD(gamma=2.0, bounds=b, nu=0.01).update_episode(X, rewards) for b in (bounds, OmegaConf.create(bounds))]
    np.testing.assert_array_equal(fits[0].predict(X), fits[1].predict(X))
    np.testing.assert_array_equal(fits[0]._k(X, X), rbf_kernel(X, X, 2.0, *bounds))
    fits[0].set_params(gamma=5.0)
    np.testing.assert_array_equal(fits[0]._k(X, X), rbf_kernel(X, X, 5.0, *bounds))
