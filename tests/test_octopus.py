"""Tests of the octopus arm (``sbrl/OctopusArm-v0``): layout, physics invariants, task."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import sbrl.envs  # noqa: F401  (registers the ids)
from sbrl.envs import octopus_arm as oa
from sbrl.envs.octopus_physics import goal_touched, octopus_derivatives

N = 10
N1 = N + 1  # index of L[0]
TIP_U, TIP_L = N, N1 + N  # node indices of U[10] and L[10]


def make(**kwargs):
    env = gym.make("sbrl/OctopusArm-v0", **kwargs)
    env.reset(seed=0)
    return env


def run(action, steps, env=None):
    env = env if env is not None else make()
    states = []
    for _ in range(steps):
        env.step(action)
        states.append(env.unwrapped.state.copy())
    return np.array(states)


def full(muscle):
    a = np.zeros((N, 3))
    a[:, {"dorsal": 0, "transverse": 1, "ventral": 2}[muscle]] = 1.0
    return a.ravel()


def tip_y(state):
    s = state.reshape(-1, 4)
    return 0.5 * (s[TIP_U, 1] + s[TIP_L, 1])


# ---- an independent, per-influence (reference-style) derivative in plain numpy -------------------
def reference_derivative(y, act):
    """dy/dt written as the reference's influence objects: one force per node and influence."""
    p = y.reshape(-1, 4)[:, :2]
    v = y.reshape(-1, 4)[:, 2:]
    mass = np.array(oa.NODE_PAIR_MASSES * 2)
    f = np.zeros((2 * N1, 2))
    rest = oa.initial_state().reshape(-1, 4)[:, :2]
    for k in range(2 * N1):  # gravity, buoyancy below the surface
        f[k] += (0.0, -oa.GRAVITY * mass[k])
        if oa.SURFACE_LEVEL - p[k, 1] > 0:
            f[k] += (0.0, oa.GRAVITY * mass[k])

    def rot90(w):
        return np.array([-w[1], w[0]])

    def rot270(w):
        return np.array([w[1], -w[0]])

    def muscle(n1, n2, a, kind, width):
        l0 = np.linalg.norm(rest[n1] - rest[n2])
        if kind == "long":
            kA, kP, kD = (0.5 * c * width**2 / l0 for c in (oa.MUSCLE_ACTIVE, oa.MUSCLE_PASSIVE, oa.MUSCLE_DAMPING))
        else:
            kA, kP, kD = (c * l0 for c in (oa.MUSCLE_ACTIVE, oa.MUSCLE_PASSIVE, oa.MUSCLE_DAMPING))
        disp = p[n2] - p[n1]
        center = p[n1] + 0.5 * disp
        unit = disp / np.linalg.norm(disp)
        u = np.linalg.norm(disp) / l0
        mag = (kA * a + kP) * (u - oa.MUSCLE_MIN_LENGTH) if u > oa.MUSCLE_MIN_LENGTH else 0.0
        mag += (v[n1] - v[n2]) @ unit * kD
        for n in (n1, n2):
            w = center - p[n]
            f[n] += w / np.linalg.norm(w) * mag

    def drag(target, axial):
        axis = (p[target] - p[axial]) / np.linalg.norm(p[target] - p[axial])
        vt = v[target] @ axis
        tang = axis * vt
        perp = v[target] - tang
        f[target] += -oa.FRICTION_TANGENTIAL * abs(vt) * tang - oa.FRICTION_PERPENDICULAR * np.linalg.norm(perp) * perp

    for c in range(N):
        i = c + 1
        d, dt, tv, vv = i - 1, i, N1 + i, N1 + i - 1
        quad = [d, dt, tv, vv]
        rest_area = 0.5 * rot90(rest[tv] - rest[d]) @ (rest[dt] - rest[vv])
        area = 0.5 * rot90(p[tv] - p[d]) @ (p[dt] - p[vv])
        pf = oa.PRESSURE * (abs(area) - abs(rest_area))
        pf = np.sign(area) * np.sign(pf) * math.sqrt(abs(pf))
        for j in range(4):
            prv, cur, nxt = quad[j], quad[(j + 1) % 4], quad[(j + 2) % 4]
            f[cur] += pf * rot270(p[cur] - p[prv]) + pf * rot270(p[nxt] - p[cur])
        width = np.linalg.norm(rest[dt] - rest[tv])
        muscle(d, dt, act[c, 0], "long", width)
        muscle(dt, tv, act[c, 1], "trans", None)
        muscle(tv, vv, act[c, 2], "long", width)
        drag(dt, d)
        drag(tv, vv)
    out = np.zeros_like(y).reshape(-1, 4)
    for k in range(2 * N1):
        if k in (0, N1):
            continue
        out[k, :2] = v[k]
        out[k, 2:] = f[k] / mass[k]
    return out.ravel()


def kernel_derivative(env, y, act):
    u = env.unwrapped
    out = np.empty_like(y)
    octopus_derivatives(
        y, act, u._mass, u.rest_areas, u._l0, u._ka, u._kp, u._kd, oa.PRESSURE, oa.GRAVITY,
        oa.SURFACE_LEVEL, oa.MUSCLE_MIN_LENGTH, oa.FRICTION_TANGENTIAL, oa.FRICTION_PERPENDICULAR,
        np.empty(2 * 2 * N1), out,
    )
    return out


# ---- layout -------------------------------------------------------------------------------------
def test_spaces_and_documented_layout():
    env = gym.make("sbrl/OctopusArm-v0")
    obs, info = env.reset(seed=0)
    assert env.observation_space.shape == (88,) and obs.shape == (88,) and obs.dtype == np.float64
    assert env.action_space.shape == (30,)
    assert np.all(env.action_space.low == 0) and np.all(env.action_space.high == 1)
    nodes = obs.reshape(22, 4)
    for i in range(N1):
        np.testing.assert_array_equal(nodes[i], [i, 1.0, 0, 0])  # U[i]
        np.testing.assert_array_equal(nodes[N1 + i], [i, 0.0, 0, 0])  # L[i]
    np.testing.assert_array_equal(info["goal"], [4.0, 2.0])
    np.testing.assert_allclose(env.unwrapped.rest_areas, np.ones(N))
    low, high = env.unwrapped.state_bounds
    assert low.shape == high.shape == (88,) and np.all(low < high)


def test_base_pair_stays_fixed():
    states = run(np.random.default_rng(0).random(30), 50)
    s = states.reshape(50, 22, 4)
    assert np.all(s[:, 0] == [0.0, 1.0, 0.0, 0.0]) and np.all(s[:, N1] == [0.0, 0.0, 0.0, 0.0])


# ---- physics: the kernel against an independent transcription ----------------------------------
def test_kernel_derivative_matches_reference_transcription():
    env = make()
    rng = np.random.default_rng(3)
    y0 = oa.initial_state()
    for trial in range(20):
        y = y0.copy()
        free = np.array([k for k in range(22) if k not in (0, N1)])
        y.reshape(-1, 4)[free, :2] += rng.normal(0, 0.15, (20, 2))
        y.reshape(-1, 4)[free, 2:] = rng.normal(0, 0.1, (20, 2))
        if trial % 2:  # some nodes above the water surface
            y.reshape(-1, 4)[free, 1] += 4.8
        act = rng.random((N, 3))
        np.testing.assert_allclose(kernel_derivative(env, y, act), reference_derivative(y, act), rtol=1e-10, atol=1e-12)


def test_one_step_is_25_rk4_substeps_of_0_2():
    env = make()
    rng = np.random.default_rng(4)
    act = rng.random((N, 3))
    y = oa.initial_state()
    h = 0.2
    for _ in range(25):
        k1 = reference_derivative(y, act)
        k2 = reference_derivative(y + h / 2 * k1, act)
        k3 = reference_derivative(y + h / 2 * k2, act)
        k4 = reference_derivative(y + h * k3, act)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    obs, *_ = env.step(act.ravel())
    np.testing.assert_allclose(obs, y, rtol=0, atol=1e-10)


def test_dorsal_and_ventral_are_mirror_images():
    # the model is symmetric about y = 1/2 under U <-> L; rounding sensitivity makes the mirror
    # diverge after a few steps, so compare the first five tightly
    sd = run(full("dorsal"), 5)
    sv = run(full("ventral"), 5)
    for a, b in zip(sd, sv):
        m = a.reshape(22, 4)[np.r_[N1:22, 0:N1]].copy()
        m[:, 1] = 1.0 - m[:, 1]
        m[:, 3] = -m[:, 3]
        np.testing.assert_allclose(m.ravel(), b, rtol=0, atol=1e-9)


def test_a_lower_axis_moves_the_whole_motion_down():
    # the reading arm_centred (axis_y = 0): below the surface the forces depend on differences
    # of positions only, so the same actions give the default motion shifted by -1/2 in y
    # (exact in the rest pose; then y near 1 and near 1/2 round differently, and 5 steps of 25
    # RK4 substeps amplify that to about 1e-9, against state changes of about 0.3 per step)
    rng = np.random.default_rng(3)
    actions = rng.integers(0, 2, (5, 30)).astype(float)
    up, down = make(), make(axis_y=0.0)
    np.testing.assert_array_equal(down.unwrapped.state.reshape(22, 4)[:, 1] + 0.5,
                                  up.unwrapped.state.reshape(22, 4)[:, 1])
    for a in actions:
        up.step(a)
        down.step(a)
        moved = down.unwrapped.state.reshape(22, 4).copy()
        moved[:, 1] += 0.5
        np.testing.assert_allclose(moved.ravel(), up.unwrapped.state, rtol=0, atol=1e-8)


def test_a_centred_arm_sees_the_two_goals_of_fig_5_7_alike():
    # (4, 2) and (4, -2) are 1.5 and 2.5 from the default axis y = 1/2, both 2 from y = 0
    for axis, distances in ((0.5, (1.5, 2.5)), (0.0, (2.0, 2.0))):
        env = make(axis_y=axis, goals=((4, 2), (4, -2)))
        rest = env.unwrapped.node_positions()
        axis_line = 0.5 * (rest[:N1, 1] + rest[N1:, 1])
        np.testing.assert_array_equal(axis_line, axis)
        assert tuple(abs(g[1] - axis) for g in env.unwrapped.goals) == distances


@pytest.mark.parametrize("axis", [float("nan"), 7.5])
def test_an_axis_off_the_position_bounds_is_refused(axis):
    with pytest.raises(ValueError, match="axis_y"):
        gym.make("sbrl/OctopusArm-v0", axis_y=axis)


# ---- physics invariants -------------------------------------------------------------------------
def test_zero_activation_motion_is_small_bounded_and_does_not_drift():
    states = run(np.zeros(30), 1000).reshape(1000, 22, 4)
    rest = oa.initial_state().reshape(22, 4)
    speed = np.linalg.norm(states[:, :, 2:], axis=2).max(axis=1)
    assert speed.max() < 0.05  # small
    assert np.abs(states[:, :, :2] - rest[:, :2]).max() < 0.2  # stays near the rest pose
    early, late = states[100:200, :, :2].mean(axis=0), states[900:1000, :, :2].mean(axis=0)
    assert np.abs(late - early).max() < 0.01  # no drift
    tip_x = states[:, TIP_U, 0]
    assert tip_x[100:].max() - tip_x[100:].min() < 0.1
    # the reference model keeps a small sustained oscillation (square-root pressure + RK4 at
    # h = 0.2): it must not have been damped away
    assert speed[-100:].min() > 2e-3
    assert tip_y(states[-1]) < 0.5 + 0.05 and tip_y(states[-1]) > 0.5 - 0.05


def test_compartment_areas_stay_near_rest_under_random_activations():
    env = make()
    rng = np.random.default_rng(5)
    ratios = []
    for t in range(600):
        a = rng.random(30) if t < 300 else (rng.random(30) < 0.5).astype(float)
        env.step(a)
        ratios.append(env.unwrapped.compartment_areas() / env.unwrapped.rest_areas)
    ratios = np.array(ratios)
    assert np.abs(ratios - 1.0).max() < 0.05


def test_full_dorsal_contraction_bends_the_arm_up_and_ventral_down():
    rest_tip = 0.5
    up = run(full("dorsal"), 50)
    down = run(full("ventral"), 50)
    assert tip_y(up[-1]) > rest_tip + 1.5
    assert tip_y(down[-1]) < rest_tip - 1.5
    assert np.all(np.diff([tip_y(s) for s in up[:20]]) > 0)  # rises from the start
    assert np.all(np.diff([tip_y(s) for s in down[:20]]) < 0)


def test_transverse_contraction_lengthens_the_arm():
    # constant area: a narrower arm must be longer
    s = run(full("transverse"), 30)[-1].reshape(22, 4)
    assert s[TIP_U, 0] > 11.0 and np.linalg.norm(s[TIP_U, :2] - s[TIP_L, :2]) < 0.95


def test_random_and_extreme_activations_never_give_nan_or_inf():
    env = make()
    rng = np.random.default_rng(6)
    for t in range(1000):
        a = rng.random(30) if t % 200 < 100 else (rng.random(30) < 0.5).astype(float)
        obs, r, term, trunc, _ = env.step(a)
        assert np.all(np.isfinite(obs)) and np.isfinite(r)
        if term or trunc:
            env.reset()
    obs, *_ = env.step(np.full(30, 1e6))  # clipped to [0, 1]
    assert np.all(np.isfinite(obs))


def test_out_of_range_actions_are_clipped():
    a = run(np.full(30, 5.0), 3)
    b = run(np.ones(30), 3)
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="action"):
        make().step(np.zeros(29))
    c = run(np.full(30, np.inf), 3)  # inf is out of range too: clipped to 1
    np.testing.assert_array_equal(c, b)


def test_nan_action_is_refused_with_its_index():
    a = np.zeros(30)
    a[7] = np.nan
    with pytest.raises(ValueError, match="NaN at index 7"):
        make().step(a)


def test_masses_are_the_settings_files_ten_digits():
    # 1/(1 + 0.01 i), less 0.1 from i = 6 on and 0.2 at i = 10, to ten decimal places
    expected = [round(1 / (1 + 0.01 * i) - (0.1 if i >= 6 else 0.0) - (0.1 if i == 10 else 0.0), 10)
                for i in range(N1)]
    np.testing.assert_allclose(oa.NODE_PAIR_MASSES, expected, rtol=0, atol=1e-10)


@pytest.mark.parametrize("goal", [(20.0, 0.0), (0.0, -14.0), (10.0, 10.0)])
def test_goal_outside_the_workspace_is_refused(goal):
    with pytest.raises(ValueError, match="outside the arm's workspace"):
        gym.make("sbrl/OctopusArm-v0", goals=(goal,))
    with pytest.raises(ValueError, match="outside the arm's workspace"):
        make().reset(options={"goal": goal})


def test_no_node_leaves_the_workspace():
    env = make()
    rng = np.random.default_rng(1)
    stretch = full("transverse")
    for t in range(200):
        env.step(stretch if t < 100 else rng.integers(0, 2, 30).astype(float))
        p = env.unwrapped.node_positions()
        assert np.hypot(p[:, 0] - oa.WORKSPACE_CENTRE[0], p[:, 1] - oa.WORKSPACE_CENTRE[1]).max() <= oa.WORKSPACE_RADIUS


# ---- task ---------------------------------------------------------------------------------------
def test_touching_the_goal_terminates_with_reward_ten():
    env = gym.make("sbrl/OctopusArm-v0", goals=((4.5, 0.5),))  # inside compartment 4 at rest
    env.reset(seed=0)
    obs, r, term, trunc, info = env.step(np.zeros(30))
    assert r == 10.0 and term and not trunc and info["touched"]


def test_not_touching_costs_a_hundredth_per_step():
    env = make()
    for _ in range(20):
        obs, r, term, trunc, info = env.step(np.zeros(30))
        assert r == -0.01 and not term and not trunc and not info["touched"]


@pytest.mark.parametrize("goal, up", [((4.0, 2.0), True), ((4.0, -2.0), False)])
def test_an_s_shaped_contraction_reaches_the_goal(goal, up):
    # a hand-made policy like the dissertation's "s-shaped" action (Figure 5.6): the proximal
    # three compartments contract on one side, the distal seven on the other; the mirrored
    # policy reaches the mirrored goal
    a = np.zeros((N, 3))
    a[:3, 0 if up else 2] = 1.0
    a[3:, 2 if up else 0] = 1.0
    env = gym.make("sbrl/OctopusArm-v0", goals=(goal,))
    env.reset(seed=0)
    total = 0.0
    for steps in range(1, 101):
        _, r, term, trunc, _ = env.step(a.ravel())
        total += r
        if term:
            break
    assert term and r == 10.0 and steps < 50
    assert total == pytest.approx(10.0 - 0.01 * (steps - 1))


def test_goal_inside_test_uses_the_quadrilaterals():
    y = oa.initial_state()
    assert goal_touched(y, N, 0.5, 0.5) and goal_touched(y, N, 9.99, 0.01)
    assert not goal_touched(y, N, 4.0, 2.0) and not goal_touched(y, N, 10.01, 0.5)
    assert not goal_touched(y, N, -0.01, 0.5) and not goal_touched(y, N, 5.0, 1.01)
    # a deformed compartment: only the points inside the quadrilateral count
    y.reshape(-1, 4)[1, 1] = 2.0  # U[1] moves up to (1, 2): compartment 0 gets a slanted top
    assert goal_touched(y, N, 0.8, 1.5) and not goal_touched(y, N, 0.2, 1.5)


def test_goals_cycle_per_episode_and_can_be_observed():
    env = gym.make("sbrl/OctopusArm-v0", goals=((4, 2), (4, -2)), goal_in_obs=True)
    assert env.observation_space.shape == (90,)
    assert env.unwrapped.state_bounds[0].shape == (90,)
    seen = []
    obs, info = env.reset(seed=1)
    seen.append(tuple(obs[-2:]))
    np.testing.assert_array_equal(obs[-2:], info["goal"])
    for _ in range(3):
        obs, _ = env.reset()
        seen.append(tuple(obs[-2:]))
    assert seen == [(4, 2), (4, -2), (4, 2), (4, -2)]
    obs, _ = env.reset(seed=1)  # a seeded reset restarts the cycle
    assert tuple(obs[-2:]) == (4, 2)
    obs, _ = env.reset(options={"goal": (5.0, 1.0)})
    assert tuple(obs[-2:]) == (5.0, 1.0)
    obs, _ = env.reset()
    assert tuple(obs[-2:]) == (4, -2)  # an explicit goal does not advance the cycle
    with pytest.raises(ValueError, match="goals"):
        env.reset(options={"goal": (1.0, 2.0, 3.0)})


def test_random_goal_order_is_seeded():
    def draws(seed):
        env = gym.make("sbrl/OctopusArm-v0", goals=((4, 2), (4, -2), (6, 0)), goal_order="random")
        env.reset(seed=seed)
        return [tuple(env.reset()[1]["goal"]) for _ in range(30)]

    assert draws(0) == draws(0)
    assert len(set(draws(0))) == 3


def test_render_draws_the_goal():
    env = gym.make("sbrl/OctopusArm-v0", render_mode="rgb_array", goals=((4, 2),))
    env.reset(seed=0)
    a = env.render()
    env = gym.make("sbrl/OctopusArm-v0", render_mode="rgb_array", goals=((8, -4),))
    env.reset(seed=0)
    b = env.render()
    assert a.shape == (480, 480, 3)
    rows, cols = np.nonzero(np.any(a != b, axis=2))
    # the goals differ by (4, -6) world units = (137, 206) px
    assert cols.max() - cols.min() > 120 and rows.max() - rows.min() > 180
