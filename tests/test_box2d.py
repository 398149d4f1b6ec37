"""Section 6.3.3's Box2D tasks: sbrl's LunarLander and CarRacing envs, the seeded-reset
greedy evaluation, and a smoke job of each box2d_practice arm."""

from __future__ import annotations

import importlib.util

import gymnasium as gym
import numpy as np
import pytest
from omegaconf import OmegaConf

from sbrl import app, tracking
from sbrl.agents.common import StateActionInputs, fixed_start_states, greedy_evaluation, make_env, seeded_starts

pytestmark = pytest.mark.skipif(importlib.util.find_spec("Box2D") is None,
                                reason="Box2D is not importable: install the 'box2d' extra")

LUNAR = OmegaConf.create({"id": "sbrl/LunarLander-v3", "kwargs": {}})
CAR = OmegaConf.create({"id": "sbrl/CarRacing-v3", "kwargs": {"continuous": False}})


def test_pixel_features_average_grey_blocks_into_unit_range():
    from sbrl.envs.box2d import pixel_features

    frame = np.zeros((96, 96, 3), dtype=np.uint8)
    frame[:8, :8] = 255            # block (0, 0) white
    frame[:8, 8:16, 0] = 255       # block (0, 1) red only: grey 1/3
    frame[8:16, :4] = 255          # block (1, 0) half white
    f = pixel_features(frame)
    assert f.shape == (144,)
    assert f[0] == 1.0 and np.isclose(f[1], 1 / 3) and np.isclose(f[12], 0.5)
    assert np.count_nonzero(f) == 3
    assert pixel_features(frame, block=16).shape == (36,)


def test_car_racing_observations_are_144_features_in_the_unit_box():
    env = make_env(CAR)
    obs, _ = env.reset(seed=3)
    assert obs.shape == (144,) and obs.dtype == np.float64
    for a in (3, 3, 1, 0):
        obs, *_ = env.step(a)
        assert obs.shape == (144,) and np.all((obs >= 0) & (obs <= 1))
        assert env.observation_space.contains(obs)
    low, high = env.unwrapped.state_bounds
    np.testing.assert_array_equal(low, np.zeros(144))
    np.testing.assert_array_equal(high, np.ones(144))
    assert env.action_space.n == 5
    inputs = StateActionInputs(env)
    np.testing.assert_array_equal(inputs.action_values.ravel(), np.arange(5))  # the action index
    env.close()


def test_lunar_lander_bounds_are_its_observation_box_and_actions_are_indices():
    env = make_env(LUNAR)
    low, high = env.unwrapped.state_bounds
    np.testing.assert_array_equal(low, env.observation_space.low.astype(float))
    np.testing.assert_array_equal(high, env.observation_space.high.astype(float))
    assert np.all(np.isfinite(low)) and np.all(np.isfinite(high))
    inputs = StateActionInputs(env)
    assert inputs.bounds[0].shape == (9,)
    np.testing.assert_array_equal(inputs.action_values.ravel(), np.arange(4))
    assert seeded_starts(env)
    assert not seeded_starts(gym.make("sbrl/MountainCar-v0"))
    env.close()


def test_seeded_starts_are_reset_seeds_and_the_evaluation_is_deterministic():
    starts = fixed_start_states(LUNAR, 3, seed=12345)
    assert starts.shape == (3, 1) and np.all(starts == np.round(starts))
    np.testing.assert_array_equal(starts, fixed_start_states(LUNAR, 3, seed=12345))

    def q(states):  # a fixed non-trivial greedy policy
        s = np.atleast_2d(states)
        return np.stack([s[:, 0], -s[:, 0], s[:, 1], s[:, 4]], axis=1)

    first = greedy_evaluation(LUNAR, q, starts, 300, record=True)
    second = greedy_evaluation(LUNAR, q, starts, 300, record=True)
    np.testing.assert_array_equal(first["returns"], second["returns"])
    for a, b in zip(first["trajectories"], second["trajectories"]):
        np.testing.assert_array_equal(a, b)
    # each episode starts where a reset with its seed starts; different seeds, different episodes
    env = make_env(LUNAR).unwrapped
    for seed, path in zip(starts[:, 0], first["trajectories"]):
        np.testing.assert_array_equal(path[0], np.asarray(env.reset(seed=int(seed))[0], dtype=float))
    assert len({float(r) for r in first["returns"]}) > 1
    with pytest.raises(ValueError, match="reset seeds"):
        greedy_evaluation(LUNAR, q, np.zeros((2, 8)), 10)


def test_near_zero_share_counts_states_far_from_every_basis():
    from experiments.box2d_practice import largest_features, near_zero_share

    env = make_env(LUNAR)
    inputs = StateActionInputs(env)
    env.close()
    basis = inputs.pairs(np.zeros((1, 8)), np.array([0]))
    states = np.zeros((2, 8))
    states[1, :2] = 2.5  # far corner of (x, y)
    best = largest_features(states, basis, inputs, gamma=1.0)
    assert best[0] == 1.0 and best[1] < 0.01
    assert near_zero_share(states, basis, inputs, 1.0) == {"near_zero_share": 0.5,
                                                           "max_feature_median": pytest.approx(np.median(best))}


@pytest.mark.parametrize("arm", ["lunar_lander", "car_racing"])
def test_smoke_job_of_each_arm_logs_the_near_zero_share(arm, tracking_store):
    cfg = app.compose_job(["experiment=box2d_practice", "profile=smoke", f"arm=box2d_practice/{arm}"])
    run = tracking.client().get_run(app.run_job(cfg))
    assert run.info.status == "FINISHED"
    m = run.data.metrics
    for key in ("near_zero_share_first", "near_zero_share_last", "return", "practice_crash_share",
                "practice_n_basis"):
        assert key in m, key
    assert 0 <= m["near_zero_share_first"] <= 1 and 0 <= m["near_zero_share_last"] <= 1
    assert m["practice_replay_exact"] == 1.0  # the crash count replays the practice exactly
    history = tracking.client().get_metric_history(run.info.run_id, "near_zero_share")
    assert sorted(h.step for h in history) == [0, 1, int(cfg.agent.n_minibatches)]
    assert len(tracking.client().get_metric_history(run.info.run_id, "return")) == int(cfg.agent.n_minibatches) + 1


def test_practice_crashes_counts_terminal_minus_100_episodes():
    from experiments.box2d_practice import practice_crashes
    from sbrl.practice import collect

    env = make_env(LUNAR)
    samples = collect(env, "dynamics", 400, np.random.default_rng(0), env_seed=7)
    env.close()
    out = practice_crashes(LUNAR, samples, 7)
    assert out["practice_replay_exact"] == 1.0
    assert out["practice_episodes"] >= 2 and 0 < out["practice_crashes"] <= out["practice_episodes"]
    assert 0 < out["practice_crash_share"] <= 1
