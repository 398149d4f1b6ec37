"""Tests of the dissertation's environments (issue 4), except the octopus arm's physics."""

from __future__ import annotations

import importlib.util
import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sbrl.envs
from sbrl.envs import marble, pole_balancing

ALL_IDS = sbrl.envs.ENV_IDS
RENDER_IDS = ("sbrl/MountainCar-v0", "sbrl/PoleBalancing-v0", "sbrl/OctopusArm-v0")


# ---- API ----------------------------------------------------------------------------------------
def test_every_id_is_registered_with_its_step_limit():
    expected = {
        "sbrl/TwoState-v0": 500,
        "sbrl/Chain-v0": 500,
        "sbrl/Marble-v0": 500,
        "sbrl/MountainCar-v0": 1000,
        "sbrl/PoleBalancing-v0": 1000,
        "sbrl/OctopusArm-v0": 1000,
        "sbrl/ContinuousChain-v0": 50,
    }
    assert set(ALL_IDS) == set(expected)
    for env_id, steps in expected.items():
        assert gym.spec(env_id).max_episode_steps == steps


@pytest.mark.parametrize(
    "env_id, kwargs",
    [(i, {}) for i in ALL_IDS]
    + [
        ("sbrl/Chain-v0", {"n_states": 5}),
        ("sbrl/Chain-v0", {"n_states": 41, "absorbing_ends": False}),
        ("sbrl/Marble-v0", {"absorbing_walls": False}),
        ("sbrl/OctopusArm-v0", {"goals": ((4, 2), (4, -2)), "goal_in_obs": True}),
        ("sbrl/OctopusArm-v0", {"goals": ((4, 2), (4, -2)), "goal_order": "random"}),
    ],
)
# The pole's velocities and the arm's coordinates are unbounded in the physics: their Box bounds
# are +-inf on purpose (finite normalisation bounds are in ``state_bounds``).
@pytest.mark.filterwarnings("ignore:.*Box observation space m..imum value is .?infinity:UserWarning")
def test_check_env_passes(env_id, kwargs):
    env = gym.make(env_id, **kwargs)
    check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_same_seed_same_actions_same_trajectory(env_id):
    n_steps = 60 if "Octopus" in env_id else 300

    def rollout(seed):
        env = gym.make(env_id)
        env.action_space.seed(1234)
        actions = [env.action_space.sample() for _ in range(n_steps)]
        obs, _ = env.reset(seed=seed)
        traj = [np.atleast_1d(np.asarray(obs, dtype=np.float64))]
        for a in actions:
            obs, r, term, trunc, _ = env.step(a)
            traj.append(np.append(np.asarray(obs, dtype=np.float64), [r, term, trunc]))
            if term or trunc:
                obs, _ = env.reset()
                traj.append(np.atleast_1d(np.asarray(obs, dtype=np.float64)))
        return np.concatenate(traj)

    a, b = rollout(7), rollout(7)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("env_id", ["sbrl/TwoState-v0", "sbrl/Chain-v0", "sbrl/Marble-v0",
                                    "sbrl/MountainCar-v0", "sbrl/PoleBalancing-v0"])
def test_seeds_change_the_random_start(env_id):
    env = gym.make(env_id, **({"n_states": 101} if "Chain" in env_id else {}))
    starts = {tuple(np.atleast_1d(env.reset(seed=s)[0]).tolist()) for s in range(20)}
    assert len(starts) > 1


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_state_bounds_are_finite_and_match_the_observation(env_id):
    env = gym.make(env_id).unwrapped
    low, high = env.state_bounds
    obs, _ = env.reset(seed=0)
    assert low.shape == high.shape == np.atleast_1d(obs).shape
    assert np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(low < high)
    space = env.observation_space
    if isinstance(space, gym.spaces.Box):
        finite = np.isfinite(space.low)
        np.testing.assert_array_equal(low[finite], space.low[finite])
        np.testing.assert_array_equal(high[finite], space.high[finite])
    else:
        assert low[0] == 0 and high[0] == space.n - 1


def test_non_episodic_tasks_truncate_at_their_limit():
    for env_id in ("sbrl/TwoState-v0", "sbrl/Chain-v0", "sbrl/Marble-v0", "sbrl/PoleBalancing-v0"):
        env = gym.make(env_id)
        env.reset(seed=0)
        limit = gym.spec(env_id).max_episode_steps
        for t in range(1, limit + 1):
            _, _, term, trunc, _ = env.step(env.action_space.sample())
            assert not term
            assert trunc == (t == limit)


@pytest.mark.parametrize(
    "env_id, kwargs, match",
    [
        ("sbrl/Chain-v0", {"n_states": 2}, "n_states"),
        ("sbrl/Chain-v0", {"n_states": 4}, "n_states"),
        ("sbrl/Chain-v0", {"n_states": 7.0}, "n_states"),
        ("sbrl/Chain-v0", {"n_states": True}, "n_states"),
        ("sbrl/Marble-v0", {"start_state": (6.0, 0.0)}, "start_state"),
        ("sbrl/MountainCar-v0", {"start_state": (-0.3,)}, "start_state"),
        ("sbrl/PoleBalancing-v0", {"start_state": (0, 0, 7.0, 0)}, "start_state"),
        ("sbrl/PoleBalancing-v0", {"render_mode": "ansi"}, "render_mode"),
        ("sbrl/OctopusArm-v0", {"goals": (4, 2)}, "goals"),
        ("sbrl/OctopusArm-v0", {"goals": ()}, "goals"),
        ("sbrl/OctopusArm-v0", {"goals": ((4, 2, 1),)}, "goals"),
        ("sbrl/OctopusArm-v0", {"goals": ((4, float("nan")),)}, "goals"),
        ("sbrl/OctopusArm-v0", {"goal_order": "shuffle"}, "goal_order"),
    ],
)
@pytest.mark.filterwarnings("ignore:.*render_mode.*:UserWarning")
def test_bad_kwargs_raise_value_error_naming_the_argument(env_id, kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(env_id, **kwargs)


def test_bad_start_state_options_raise_value_error():
    with pytest.raises(ValueError, match="start_state"):
        gym.make("sbrl/Chain-v0", n_states=5).reset(options={"start_state": 3})
    with pytest.raises(ValueError, match="start_state"):
        gym.make("sbrl/TwoState-v0").reset(options={"start_state": 2})
    with pytest.raises(ValueError, match="start_state"):
        gym.make("sbrl/MountainCar-v0").reset(options={"start_state": (0.0, 0.1)})


# ---- two-state ----------------------------------------------------------------------------------
def test_two_state_transition_table_exhaustively():
    # section 3.3: a = 0 stays, a = 1 switches; R = 0 if s == a else 1
    expected_next = {(0, 0): 0, (0, 1): 1, (1, 0): 1, (1, 1): 0}
    expected_reward = {(0, 0): 0.0, (0, 1): 1.0, (1, 0): 1.0, (1, 1): 0.0}
    env = gym.make("sbrl/TwoState-v0")
    for (s, a), s_next in expected_next.items():
        obs, _ = env.reset(options={"start_state": s})
        assert obs == s
        obs, r, term, trunc, _ = env.step(a)
        assert (obs, r, term, trunc) == (s_next, expected_reward[(s, a)], False, False)
    nxt, rew = env.unwrapped.transition_table()
    for (s, a), s_next in expected_next.items():
        assert nxt[s, a] == s_next and rew[s, a] == expected_reward[(s, a)]


def test_two_state_optimal_policy_earns_one_every_step():
    env = gym.make("sbrl/TwoState-v0")
    obs, _ = env.reset(seed=3)
    total = 0.0
    for _ in range(500):
        obs, r, _, trunc, _ = env.step(1 - obs)
        total += r
    assert total == 500.0 and trunc


# ---- chain --------------------------------------------------------------------------------------
@pytest.mark.parametrize("n_states", [3, 5, 21, 41, 101])
@pytest.mark.parametrize("absorbing", [True, False])
def test_chain_transition_table_exhaustively(n_states, absorbing):
    b = (n_states - 1) // 2
    env = gym.make("sbrl/Chain-v0", n_states=n_states, absorbing_ends=absorbing)
    assert env.observation_space.n == n_states and env.unwrapped.b == b
    table_next, table_reward = env.unwrapped.transition_table()
    for s in range(-b, b + 1):
        for j, a in enumerate((-1, 0, 1)):
            if -b < s < b:
                s_next = s + a
            elif absorbing:
                s_next = s  # the dissertation: "s_t otherwise"
            else:
                s_next = min(max(s + a, -b), b)
            reward = 1.0 if -b / 10 < s < b / 10 else 0.0
            obs, _ = env.reset(options={"start_state": s})
            assert obs == s + b
            obs, r, term, trunc, _ = env.step(j)
            assert obs == s_next + b and r == reward and not term and not trunc
            assert table_next[s + b, j] == s_next + b and table_reward[s + b, j] == reward


def test_chain_small_case_by_hand():
    # b = 2: states -2..2 are indices 0..4; only s = 0 is rewarded (|s| < 0.2); ends absorb.
    nxt, rew = gym.make("sbrl/Chain-v0", n_states=5).unwrapped.transition_table()
    np.testing.assert_array_equal(nxt, [[0, 0, 0], [0, 1, 2], [1, 2, 3], [2, 3, 4], [4, 4, 4]])
    np.testing.assert_array_equal(rew[:, 0], [0, 0, 1, 0, 0])
    # b = 20: the goal region -2 < s < 2 is s in {-1, 0, 1}
    _, rew = gym.make("sbrl/Chain-v0", n_states=41).unwrapped.transition_table()
    assert np.flatnonzero(rew[:, 1]).tolist() == [19, 20, 21]


# ---- marble -------------------------------------------------------------------------------------
def test_marble_interior_steps_follow_the_equations():
    env = gym.make("sbrl/Marble-v0").unwrapped
    rng = np.random.default_rng(0)
    for _ in range(500):
        x, v = rng.uniform(-4.0, 4.0), rng.uniform(-9.0, 9.0)
        j = int(rng.integers(3))
        a = (-1.0, 0.0, 1.0)[j]
        env.reset(options={"start_state": (x, v)})
        obs, r, term, trunc, _ = env.step(j)
        x1, v1 = x + v * 0.1, v + (2 * a - 0.2 * v) * 0.1
        if -5 < x1 < 5:
            np.testing.assert_allclose(obs, [x1, v1], rtol=0, atol=1e-12)
        else:
            np.testing.assert_array_equal(obs, [math.copysign(5.0, x1), 0.0])
        assert r == (1.0 if -1 < x < 1 else 0.0)
        assert not term and not trunc


def test_marble_walls():
    env = gym.make("sbrl/Marble-v0").unwrapped
    env.reset(options={"start_state": (4.95, 2.0)})
    obs, *_ = env.step(2)
    np.testing.assert_array_equal(obs, [5.0, 0.0])  # hits the wall: clipped, stopped
    for _ in range(20):  # absorbing (the dissertation's "otherwise" branch)
        obs, r, *_ = env.step(0)
        np.testing.assert_array_equal(obs, [5.0, 0.0])
        assert r == 0.0
    free = gym.make("sbrl/Marble-v0", absorbing_walls=False).unwrapped
    free.reset(options={"start_state": (-5.0, 0.0)})
    obs, *_ = free.step(0)  # pushed into the wall: stays, stopped
    np.testing.assert_allclose(obs, [-5.0, -0.2])
    obs, *_ = free.step(1)
    np.testing.assert_allclose(obs, [-5.0, 0.0])
    obs, *_ = free.step(2)  # pushed away from the left wall
    np.testing.assert_allclose(obs, [-5.0, 0.2])
    obs, *_ = free.step(1)
    assert obs[0] > -5.0


def test_marble_speed_never_exceeds_terminal_speed():
    env = gym.make("sbrl/Marble-v0", absorbing_walls=False)
    env.reset(seed=0, options={"start_state": (0.0, 0.0)})
    speeds = []
    for t in range(2000):
        obs, *_ = env.step(2 if (t // 300) % 2 == 0 else 0)
        assert env.observation_space.contains(obs)
        speeds.append(abs(obs[1]))
    assert max(speeds) <= marble.V_MAX


# ---- mountain car -------------------------------------------------------------------------------
def test_mountain_car_follows_the_classic_equations_and_matches_gymnasium():
    ours = gym.make("sbrl/MountainCar-v0").unwrapped
    ref = gym.make("MountainCar-v0").unwrapped
    ref.reset(seed=0)
    rng = np.random.default_rng(1)
    for _ in range(1000):
        x, v = rng.uniform(-1.2, 0.5), rng.uniform(-0.07, 0.07)
        j = int(rng.integers(3))
        a = j - 1
        ours.reset(options={"start_state": (x, v)})
        obs, r, term, _, _ = ours.step(j)
        v1 = min(max(v + 0.001 * a - 0.0025 * math.cos(3 * x), -0.07), 0.07)
        x1 = min(max(x + v1, -1.2), 0.6)
        if x1 == -1.2 and v1 < 0:
            v1 = 0.0
        np.testing.assert_allclose(obs, [x1, v1], rtol=0, atol=1e-15)
        assert term == (x1 >= 0.5) and r == (0.0 if x1 >= 0.5 else -1.0)
        ref.state = np.array([x, v])
        ref_obs, _, ref_term, _, _ = ref.step(j)
        np.testing.assert_allclose(obs, ref_obs, rtol=0, atol=1e-6)  # gymnasium is float32
        assert term == ref_term


def test_mountain_car_goal_terminates_with_reward_zero():
    env = gym.make("sbrl/MountainCar-v0")
    env.reset(options={"start_state": (0.49, 0.05)})
    obs, r, term, trunc, _ = env.step(2)
    assert obs[0] >= 0.5 and r == 0.0 and term and not trunc


def test_mountain_car_left_wall_stops_the_car():
    env = gym.make("sbrl/MountainCar-v0")
    env.reset(options={"start_state": (-1.19, -0.05)})
    obs, r, term, _, _ = env.step(0)
    assert obs[0] == -1.2 and obs[1] == 0.0 and r == -1.0 and not term


def test_mountain_car_random_restart_covers_the_state_space():
    env = gym.make("sbrl/MountainCar-v0")
    starts = np.array([env.reset(seed=s)[0] for s in range(2000)])
    assert starts[:, 0].min() >= -1.2 and starts[:, 0].max() < 0.5
    assert starts[:, 1].min() >= -0.07 and starts[:, 1].max() <= 0.07
    assert starts[:, 0].min() < -1.1 and starts[:, 0].max() > 0.4  # not gymnasium's [-0.6, -0.4]
    assert starts[:, 1].min() < -0.06 and starts[:, 1].max() > 0.06


def test_mountain_car_figure_4_4_start():
    env = gym.make("sbrl/MountainCar-v0", start_state=(-0.3, 0.0))
    obs, _ = env.reset(seed=5)
    np.testing.assert_array_equal(obs, [-0.3, 0.0])
    obs, _ = gym.make("sbrl/MountainCar-v0").reset(options={"start_state": (-0.3, 0.0)})
    np.testing.assert_array_equal(obs, [-0.3, 0.0])


def test_mountain_car_energy_pumping_policy_reaches_the_goal():
    env = gym.make("sbrl/MountainCar-v0", start_state=(-0.3, 0.0))
    obs, _ = env.reset()
    for t in range(1000):
        obs, r, term, trunc, _ = env.step(2 if obs[1] >= 0 else 0)
        if term:
            break
    assert term and t < 200 and r == 0.0


# ---- pole balancing -----------------------------------------------------------------------------
def test_pole_euler_step_by_hand():
    # state x = 0.1, x_dot = 0.2, theta = pi + 0.1 (leaning towards +x), theta_dot = -0.3, F = +10
    env = gym.make("sbrl/PoleBalancing-v0").unwrapped
    env.reset(options={"start_state": (0.1, 0.2, math.pi + 0.1, -0.3)})
    obs, r, term, trunc, _ = env.step(2)
    g, mc, mp, l, tau, muc, mup, F = 9.8, 1.0, 0.1, 0.5, 0.02, 0.00005, 0.005, 10.0
    M = mc + mp
    phi, phid = 0.1, -0.3
    num = g * math.sin(phi) + math.cos(phi) * (
        (-F - mp * l * phid**2 * math.sin(phi) + muc * 1.0) / M
    ) - mup * phid / (mp * l)
    phidd = num / (l * (4 / 3 - mp * math.cos(phi) ** 2 / M))
    xdd = (F + mp * l * (phid**2 * math.sin(phi) - phidd * math.cos(phi)) - muc * 1.0) / M
    expected = [0.1 + tau * 0.2, 0.2 + tau * xdd, math.pi + 0.1 + tau * phid, phid + tau * phidd]
    np.testing.assert_allclose(obs, expected, rtol=0, atol=1e-12)
    # the numbers themselves: a push to the right pulls the pole back towards upright
    assert phidd < 0 and xdd > 0
    np.testing.assert_allclose([xdd, phidd], [9.6760, -12.9290], atol=1e-4)
    assert r == 1.0 and not term and not trunc


def test_pole_without_friction_matches_gymnasium_cartpole(monkeypatch):
    monkeypatch.setattr(pole_balancing, "CART_FRICTION", 0.0)
    monkeypatch.setattr(pole_balancing, "POLE_FRICTION", 0.0)
    ours = gym.make("sbrl/PoleBalancing-v0").unwrapped
    ref = gym.make("CartPole-v1").unwrapped
    ref.reset(seed=0)
    rng = np.random.default_rng(2)
    for _ in range(300):
        s = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.2, 0.2), rng.uniform(-1, 1)])
        j = int(rng.choice([0, 2]))  # CartPole has only +-10 N
        ours.reset(options={"start_state": (s[0], s[1], (s[2] + math.pi) % (2 * math.pi), s[3])})
        obs, *_ = ours.step(j)
        ref.state, ref.steps_beyond_terminated = s.copy(), None
        ref_obs, *_ = ref.step(j // 2)
        ref_obs = np.asarray(ref_obs, dtype=np.float64)
        ref_obs[2] = (ref_obs[2] + math.pi) % (2 * math.pi)
        np.testing.assert_allclose(obs, ref_obs, rtol=0, atol=1e-5)  # CartPole returns float32


def test_pole_released_off_upright_falls_away():
    for offset in (0.02, -0.02):
        env = gym.make("sbrl/PoleBalancing-v0")
        obs, _ = env.reset(options={"start_state": (0.0, 0.0, math.pi + offset, 0.0)})
        deviations = [obs[2] - math.pi]
        for _ in range(75):
            obs, r, *_ = env.step(1)  # zero force
            deviations.append(obs[2] - math.pi)
        dev = np.array(deviations)
        assert np.all(np.sign(dev) == np.sign(offset))  # falls to the side it leans to
        growth = np.diff(np.abs(dev))
        assert growth[0] == 0 and np.all(growth[1:] > 0)  # (Euler: θ moves from step 2 on)
        assert abs(dev[-1]) > math.pi / 3 and r == 0.0  # left the rewarded region


def test_pole_swings_through_the_bottom_and_a_full_turn():
    env = gym.make("sbrl/PoleBalancing-v0", start_state=(0.0, 0.0, math.pi, 6.0))
    obs, _ = env.reset()
    unwrapped_angle, thetas = 0.0, [obs[2]]
    for _ in range(400):
        prev = obs[2]
        obs, *_ = env.step(1)
        step = (obs[2] - prev + math.pi) % (2 * math.pi) - math.pi
        unwrapped_angle += step
        thetas.append(obs[2])
    thetas = np.array(thetas)
    assert np.all((thetas >= 0) & (thetas <= 2 * math.pi))
    assert np.min(np.minimum(thetas, 2 * math.pi - thetas)) < 0.1  # passed through the bottom
    assert unwrapped_angle > 2 * math.pi  # at least one full turn


def test_pole_hanging_down_is_stable_and_earns_nothing():
    env = gym.make("sbrl/PoleBalancing-v0", start_state=(0.0, 0.0, 0.1, 0.0))
    env.reset()
    total = 0.0
    for _ in range(300):
        obs, r, *_ = env.step(1)
        total += r
        # explicit Euler slowly pumps energy into the swing (0.1 -> ~0.15 rad in 300 steps)
        assert min(obs[2], 2 * math.pi - obs[2]) < 0.2
    assert total == 0.0


def test_pole_track_end_stops_the_cart():
    env = gym.make("sbrl/PoleBalancing-v0", start_state=(2.39, 2.0, math.pi, 0.0))
    env.reset()
    obs, r, term, trunc, _ = env.step(2)
    assert obs[0] == 2.4 and obs[1] == 0.0 and not term and not trunc
    for _ in range(5):  # pushing on against the end: the cart stays there
        obs, *_ = env.step(2)
        assert obs[0] == 2.4
    for _ in range(3):  # it can be pushed back
        obs, *_ = env.step(0)
    assert obs[0] < 2.4 and obs[1] < 0


def test_pole_reward_region():
    f = pole_balancing.PoleBalancingEnv.reward_of
    assert f(np.array([0, 0, math.pi, 0])) == 1.0
    assert f(np.array([0, 0, math.pi + math.pi / 3 - 1e-6, 0])) == 1.0
    assert f(np.array([0, 0, math.pi - math.pi / 3 - 1e-6, 0])) == 0.0
    assert f(np.array([0, 0, 0.0, 0])) == 0.0


def test_pole_default_start_is_near_upright():
    env = gym.make("sbrl/PoleBalancing-v0")
    for s in range(50):
        obs, _ = env.reset(seed=s)
        assert np.all(np.abs(obs - [0, 0, math.pi, 0]) <= 0.05)


# ---- rendering ----------------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", RENDER_IDS)
def test_rgb_array_frames(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert isinstance(first, np.ndarray) and first.dtype == np.uint8 and first.ndim == 3
    assert first.shape[2] == 3 and first.std() > 0
    action = np.ones(env.action_space.shape) if "Octopus" in env_id else 2
    for _ in range(40):
        env.step(action)
    later = env.render()
    assert later.shape == first.shape and np.any(later != first)
    assert gym.make(env_id).unwrapped.render() is None


def test_mountain_car_frame_shows_the_car_where_it_is():
    left = gym.make("sbrl/MountainCar-v0", render_mode="rgb_array", start_state=(-1.0, 0.0))
    right = gym.make("sbrl/MountainCar-v0", render_mode="rgb_array", start_state=(0.3, 0.0))
    left.reset()
    right.reset()
    diff = np.any(left.render() != right.render(), axis=2)
    cols = np.flatnonzero(diff.any(axis=0))
    # the two car positions are ~ 1.3 world units apart on a 1.9-wide, 400-px view
    assert cols.max() - cols.min() > 200


# ---- Box2D (chapter 6) --------------------------------------------------------------------------
@pytest.mark.skipif(
    importlib.util.find_spec("Box2D") is None,
    reason="Box2D is not importable: install the 'box2d' extra (pip install -e .[box2d])",
)
@pytest.mark.parametrize("env_id", ["LunarLander-v3", "CarRacing-v3"])
def test_box2d_tasks_make_and_step(env_id):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.action_space.seed(0)
    for _ in range(10):
        obs, r, term, trunc, _ = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs)) and np.isfinite(r)
        if term or trunc:
            env.reset()
    env.close()
