"""fig-5.2: the continuous-jump chain (sbrl/ContinuousChain-v0), its exact Q*, the report's
mode finding, and the job and report end to end at smoke scale."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

import sbrl.envs  # noqa: F401  (registers the ids)
from experiments import fig_5_2
from sbrl import app, report, tracking
from sbrl.envs.continuous_chain import ContinuousChainEnv, move_of, optimal_q, optimal_values
from test_harness import smoke_store

GAMMA = 0.99


def chain(**kw) -> ContinuousChainEnv:
    return gym.make("sbrl/ContinuousChain-v0", **kw).unwrapped


def step_from(env, s, a):
    env.reset(options={"start_state": s})
    return env.step(np.array([a], dtype=float))


# ----- the env ---------------------------------------------------------------------------
def test_spaces_bounds_and_registration():
    env = chain()
    assert env.observation_space == gym.spaces.Box(0.0, 9.0, (1,), np.float64)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (1,), np.float64)
    assert env.n_states == 10 and env.max_move == 9
    np.testing.assert_array_equal(env.state_bounds[0], [0.0])
    np.testing.assert_array_equal(env.state_bounds[1], [9.0])
    assert gym.spec("sbrl/ContinuousChain-v0").max_episode_steps == 50
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float64 and obs.shape == (1,) and env.observation_space.contains(obs)


def test_the_move_is_k_a_rounded_half_away_from_zero_and_clipped():
    np.testing.assert_array_equal(move_of([0.0, 0.05, -0.05, 0.5 / 9, -0.5 / 9, 4.5 / 9, -4.5 / 9], 9),
                                  [0, 0, 0, 1, -1, 5, -5])
    np.testing.assert_array_equal(move_of([1.0, -1.0, 3.0, -np.inf, np.inf], 9), [9, -9, 9, -9, 9])
    np.testing.assert_array_equal(move_of([0.74, 0.76, -0.76], 2), [1, 2, -2])
    assert move_of(-4 / 9, 9) == -4


@pytest.mark.parametrize("s, a, s2, r, done", [
    (4, -4 / 9, 0, 0.5, True),       # lands on the left end
    (4, 5 / 9, 9, 1.0, True),        # lands on the right end
    (4, 0.0, 4, -1.0, False),        # stays
    (4, 2 / 9, 6, -1.0, False),
    (4, -6 / 9, 2, -1.0, False),     # t = -2: bounces off the left wall to 2
    (4, 1.0, 5, -1.0, False),        # t = 13: bounces off the right wall to 2*9 - 13 = 5
    (4, 7.0, 5, -1.0, False),        # clipped to 1
    (4, -np.inf, 5, -1.0, False),    # clipped to -1: t = -5, bounces to 5
    (1, -1 / 9, 0, 0.5, True),
    (8, 1 / 9, 9, 1.0, True),
    (8, 1.0, 1, -1.0, False),        # t = 17 -> 1
])
def test_dynamics_reward_and_termination_by_hand(s, a, s2, r, done):
    env = chain()
    obs, reward, terminated, truncated, info = step_from(env, s, a)
    assert obs[0] == s2 and reward == r and terminated is done and truncated is False
    assert info["move"] == int(move_of(a, 9))


@pytest.mark.parametrize("n_states, max_move", [(3, 1), (3, 2), (5, 1), (5, 4), (10, 3), (10, 9), (21, 20)])
def test_transition_table_exhaustively(n_states, max_move):
    env = chain(n_states=n_states, max_move=max_move, left_reward=2.0, right_reward=3.0, step_reward=-0.5)
    nxt, rew = env.transition_table()
    last = n_states - 1
    for s in range(1, last):
        for j, m in enumerate(range(-max_move, max_move + 1)):
            t = s + m
            expected = -t if t < 0 else (2 * last - t if t > last else t)
            assert nxt[s, j] == expected and 0 <= expected <= last
            if t < 0 or t > last:
                assert 0 < expected < last  # a bounce never lands on a goal (k <= N - 1)
            assert rew[s, j] == {0: 2.0, last: 3.0}.get(expected, -0.5)
            obs, r, terminated, _, _ = step_from(env, s, m / max_move)
            assert (obs[0], r, terminated) == (expected, rew[s, j], expected in (0, last))


def test_start_is_uniform_over_the_interior_and_settable():
    env = chain()
    starts = [int(env.reset(seed=k)[0][0]) for k in range(300)]
    assert set(starts) == set(range(1, 9))
    assert max(np.bincount(starts)[1:]) < 2.5 * min(np.bincount(starts)[1:])
    assert env.reset(options={"start_state": 7})[0][0] == 7.0
    for bad in (0, 9, -1, 2.0, True, "3"):
        with pytest.raises(ValueError, match="start_state"):
            env.reset(options={"start_state": bad})


def test_episodes_truncate_at_the_registered_limit():
    env = gym.make("sbrl/ContinuousChain-v0")
    env.reset(seed=0, options={"start_state": 4})
    for t in range(1, 51):
        _, r, terminated, truncated, _ = env.step(np.array([0.0]))  # stay forever
        assert r == -1.0 and not terminated and truncated == (t == 50)


@pytest.mark.parametrize("action, match", [
    (np.array([np.nan]), "NaN"), (np.array([0.1, 0.2]), "shape"), (np.array(0.3), "shape"),
    (np.zeros((1, 1)), "shape")])
def test_bad_actions_are_refused(action, match):
    env = chain()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(action)


@pytest.mark.parametrize("kwargs, match", [
    ({"n_states": 2}, "n_states"), ({"n_states": 10.0}, "n_states"), ({"n_states": True}, "n_states"),
    ({"max_move": 0}, "max_move"), ({"max_move": 10}, "max_move"), ({"max_move": 2.5}, "max_move"),
    ({"n_states": 5, "max_move": 5}, "max_move"), ({"left_reward": float("nan")}, "left_reward"),
    ({"right_reward": "1"}, "right_reward"), ({"step_reward": float("inf")}, "step_reward"),
    ({"render_mode": "human"}, "render_mode")])
@pytest.mark.filterwarnings("ignore:.*render_mode.*:UserWarning")
def test_bad_kwargs_raise_one_line_value_errors_naming_the_argument(kwargs, match):
    with pytest.raises(ValueError, match=match) as err:
        gym.make("sbrl/ContinuousChain-v0", **kwargs)
    assert "\n" not in str(err.value)


def test_bad_env_kwargs_are_a_config_error():
    with pytest.raises(app.ConfigError, match=r"env\.kwargs.*max_move"):
        app.compose_job(["experiment=fig_5_2", "profile=smoke", "+env.kwargs.max_move=12"])


# ----- Q* ----------------------------------------------------------------------------------
def test_q_star_of_the_default_chain_in_closed_form():
    """Every interior state reaches both ends in one jump: V* = 1 there, and Q*(s, a) is 0.5 on
    the jump to the left end, 1 on the jump to the right end, -1 + γ elsewhere."""
    env = chain()
    np.testing.assert_allclose(optimal_values(env, GAMMA), [0] + [1.0] * 8 + [0])
    grid = np.linspace(-1, 1, 801)
    Q = optimal_q(env, GAMMA, grid)
    assert Q.shape == (10, 801) and np.isnan(Q[[0, 9]]).all()
    for s in range(1, 9):
        m = move_of(grid, 9)
        expected = np.where(m == -s, 0.5, np.where(m == 9 - s, 1.0, -1.0 + GAMMA))
        np.testing.assert_allclose(Q[s], expected, rtol=0, atol=1e-12)
    # from state 4: the left end for a in (-0.5, -3.5/9], the right end for a in [0.5, 5.5/9)
    q4 = optimal_q(env, GAMMA, [-0.5, -0.4999, -3.51 / 9, -3.49 / 9, 0.4999, 0.5, 5.49 / 9, 5.51 / 9])[4]
    np.testing.assert_allclose(q4, [-0.01, 0.5, 0.5, -0.01, -0.01, 1.0, 1.0, -0.01], atol=1e-12)


def test_q_star_of_a_walking_chain_by_hand():
    """N = 5, k = 1 (one state per step, no bounce reaches a goal), γ = 0.9: V*(3) = 1 (step
    right), V*(1) = 0.5 (step left), V*(2) = -1 + 0.9 V*(3) = -0.1."""
    env = chain(n_states=5, max_move=1)
    np.testing.assert_allclose(optimal_values(env, 0.9), [0, 0.5, -0.1, 1.0, 0], atol=1e-12)
    q2 = optimal_q(env, 0.9, [-1.0, -0.6, 0.0, 0.4, 0.6, 1.0])[2]
    np.testing.assert_allclose(q2, [-1 + 0.45, -1 + 0.45, -1 - 0.09, -1 - 0.09, -0.1, -0.1], atol=1e-12)
    # its two maxima are the edge plateaus (step left to 1, step right to 3)
    grid = np.linspace(-1, 1, 41)
    modes = fig_5_2.local_maxima(optimal_q(env, 0.9, grid)[2], grid)
    np.testing.assert_allclose(modes, [[-1.0, -0.5], [0.5, 1.0]])  # a = ±0.5 rounds away from 0
    with pytest.raises(ValueError, match="gamma"):
        optimal_values(env, 1.0)


# ----- the report's modes ---------------------------------------------------------------------
def test_local_maxima_of_a_smooth_bimodal_curve():
    grid = np.linspace(-1, 1, 801)
    q = np.exp(-20 * (grid + 0.5) ** 2) + 0.6 * np.exp(-30 * (grid - 0.4) ** 2) - 0.2
    modes = fig_5_2.local_maxima(q, grid, 0.01)
    assert modes.shape == (2, 2) and np.all(modes[:, 0] == modes[:, 1])  # strict: single points
    np.testing.assert_allclose(modes[:, 0], [-0.5, 0.4], atol=0.005)


def test_local_maxima_plateaus_edges_and_prominence():
    x = np.arange(8.0)
    np.testing.assert_array_equal(fig_5_2.local_maxima([0, 0, 1, 1, 1, 0, 2, 2], x), [[2, 4], [6, 7]])
    np.testing.assert_array_equal(fig_5_2.local_maxima([3, 2, 1, 0, 1, 2, 3, 4], x), [[0, 0], [7, 7]])
    assert len(fig_5_2.local_maxima(np.ones(8), x)) == 0  # a constant has no mode
    np.testing.assert_array_equal(fig_5_2.local_maxima([0, 1, 2, 3, 3, 3, 3, 3], x), [[3, 7]])  # a top at the edge
    ripple = [0, 1, 0.995, 0.996, 0.5, 0.2, 0.3, 0.0]  # a 0.001 ripple on the shoulder, a 0.1 bump
    np.testing.assert_array_equal(fig_5_2.local_maxima(ripple, x), [[1, 1], [3, 3], [6, 6]])
    np.testing.assert_array_equal(fig_5_2.local_maxima(ripple, x, 0.01), [[1, 1], [6, 6]])
    np.testing.assert_array_equal(fig_5_2.local_maxima(ripple, x, 0.2), [[1, 1]])
    assert len(fig_5_2.local_maxima([np.nan] * 8, x)) == 0
    with pytest.raises(ValueError):
        fig_5_2.local_maxima([1, 2], x)


def test_distance_to_modes():
    modes = np.array([[-0.5, -0.4], [0.3, 0.3]])
    assert fig_5_2.distance_to_modes(-0.45, modes) == 0.0
    assert fig_5_2.distance_to_modes(-0.2, modes) == pytest.approx(0.2)
    assert fig_5_2.distance_to_modes(0.5, modes) == pytest.approx(0.2)
    assert fig_5_2.distance_to_modes(0.0, np.zeros((0, 2))) == float("inf")


def test_rv_table_and_run_statistics_on_a_synthetic_q():
    """Two RVs on the maxima of a known Q(s, ·) and one in its dip: 2 of 3 at a learned mode."""
    grid = np.linspace(-1, 1, 801)
    states = np.arange(10.0)
    bump = np.exp(-20 * (grid + 0.44) ** 2) + np.exp(-20 * (grid - 0.56) ** 2)
    q_learned = np.tile(bump, (10, 1))
    q_true = optimal_q(chain(), GAMMA, grid)
    rv = np.array([[4.0, -0.45], [4.0, 0.6], [3.0, 0.05]])
    weights = np.array([1.0, 1.0, -0.5])
    t = fig_5_2.rv_table(grid, states, q_learned, q_true, rv, weights)
    np.testing.assert_array_equal(t["at_learned_mode"], [True, True, False])
    np.testing.assert_array_equal(t["at_true_mode"], [True, True, False])
    assert t["distance_true"][0] == 0.0 and t["distance_true"][1] == 0.0  # inside the landing steps
    stats = fig_5_2.run_statistics(grid, states, q_learned, q_true, rv, weights)
    assert stats["rv_share_at_modes"] == pytest.approx(2 / 3)
    assert stats["rv_share_at_modes_positive"] == 1.0 and stats["n_rv_positive"] == 2
    assert stats["n_modes_state4"] == 2 and stats["n_rv_final"] == 3
    empty = fig_5_2.run_statistics(grid, states, q_learned, q_true, np.zeros((0, 2)), np.zeros(0))
    assert empty["rv_share_at_modes"] == 0.0 and empty["n_rv_final"] == 0


def test_the_agent_is_chapter_5s():
    cfg = app.compose_job(["experiment=fig_5_2"])
    assert cfg.env.id == "sbrl/ContinuousChain-v0" and cfg.agent.kind == "replay_rvm"
    assert (cfg.fa.gamma, cfg.fa.max_iter, cfg.fa.tol, cfg.fa.bias) == (10.0, 100, 1e-5, False)
    assert (cfg.agent.search, cfg.agent.blend_c, cfg.agent.discount) == ("rv_sampling", 0.6, 0.99)
    assert (cfg.exploration.start, cfg.exploration.end, cfg.exploration.steps) == (1.0, 0.01, cfg.agent.n_episodes)


# ----- the job and the report at smoke scale --------------------------------------------------------
@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """The smoke sweep of fig-5.2 (seeds 0 and 1)."""
    return smoke_store(tmp_path_factory.mktemp("store-5-2"), ["fig_5_2"])


def test_a_smoke_job_is_exactly_repeatable(store, monkeypatch):
    monkeypatch.setenv("MLFLOW_TRACKING_URI", store)
    first = tracking.find_job_run("fig-5.2", "rv_sampling", 0, "smoke")
    cfg = app.compose_job(["experiment=fig_5_2", "profile=smoke", "seed=0", "force=true"])
    again = tracking.client().get_run(app.run_job(cfg))
    assert again.info.run_id != first.info.run_id

    def stripped(run):
        return {k: v for k, v in run.data.metrics.items() if not k.startswith("time")}

    assert stripped(again) == stripped(first)
    a, b = (tracking.download_npz(r.info.run_id, "q_grid") for r in (first, again))
    assert set(a) == set(b)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])


def test_the_job_logs_q_on_the_grid_with_its_rvs(store, monkeypatch):
    monkeypatch.setenv("MLFLOW_TRACKING_URI", store)
    run = tracking.find_job_run("fig-5.2", "rv_sampling", 1, "smoke")
    names = {f.path for f in tracking.client().list_artifacts(run.info.run_id)}
    assert {"target.npz", "q_grid.npz"} <= names
    g = tracking.download_npz(run.info.run_id, "q_grid")
    model = tracking.download_model(run.info.run_id, "target")
    np.testing.assert_array_equal(g["rv"], model.relevance_vectors_)
    np.testing.assert_allclose(g["q_learned"], fig_5_2.q_on_grid(model, g["states"], g["actions"]))
    np.testing.assert_allclose(g["q_true"], optimal_q(chain(), GAMMA, g["actions"]))
    stats = fig_5_2.run_statistics(g["actions"], g["states"], g["q_learned"], g["q_true"], g["rv"], g["rv_weight"])
    for key, value in stats.items():
        assert run.data.metrics[key] == pytest.approx(value, nan_ok=True)
    assert run.data.metrics["n_rv"] == len(g["rv"])
    assert 0 <= run.data.metrics["greedy_optimal_share"] <= run.data.metrics["greedy_goal_share"] <= 1


def test_report_renders_the_claim(store, tmp_path, monkeypatch):
    monkeypatch.setenv("MLFLOW_TRACKING_URI", store)
    target = report.render("fig-5.2", profile="smoke", out_dir=tmp_path)
    assert (target / "figure.png").stat().st_size > 0
    claims = pd.read_csv(target / "claims.csv")
    assert list(claims.claim_id) == ["C-5.2-rv-at-modes"]
    assert claims.verdict[0] in ("holds", "fails", "inconclusive") and claims.threshold[0] == ">= 0.8"
    data = pd.read_csv(target / "data.csv")
    assert {"rv", "q_state4", "q_star_state4"} <= set(data.kind)
    readme = (target / "README.md").read_text()
    assert "## Per run" in readme and "Notes on the paper runs" not in readme
