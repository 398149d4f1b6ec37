"""Practice (sbrl.practice) and fRVM-RL (sbrl.agents.frvm_rl): Algorithm 3 of chapter 6.

Closed-form and invariant checks: the samples stay in their box and step the real dynamics,
the targets are s′ or s′ − s exactly, the fixed basis is the de-duplicated union of the
per-dimension RVs with the mean predictor as its initial weights, the weight update is
w ← (1 − c) w_t + c w_{t+1} to the last bit, the bases never change during RL; the config's
bad values are one-line errors; a smoke job is exactly reproducible.
"""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf

from conftest import job_runs, run_cli, store_uri
from sbrl import app, tracking
from sbrl.agents.common import StateActionInputs, make_env
from sbrl.agents.frvm_rl import FixedBasisBlend
from sbrl.envs.mountain_car import ACTIONS, MountainCarEnv
from sbrl.envs.pole_balancing import FORCES, PoleBalancingEnv
from sbrl.heuristics import UnionBlend
from sbrl.practice import PracticeSamples, collect, collect_dynamics, practise, targets, union_basis

CAR = OmegaConf.create({"id": "sbrl/MountainCar-v0", "kwargs": {}})
POLE = OmegaConf.create({"id": "sbrl/PoleBalancing-v0", "kwargs": {}})
TEXT_BOX = ([-1.2, -2.0], [0.5, 2.0])  # section 6.3.1's practice box


# --------------------------------------------------------------------------------------
# Samples and targets
# --------------------------------------------------------------------------------------
def test_random_practice_stays_in_its_box_and_steps_the_dynamics():
    env = make_env(CAR)
    s = collect(env, "random", 500, np.random.default_rng(1), env_seed=3, box=TEXT_BOX)
    low, high = (np.array(b) for b in TEXT_BOX)
    assert s.states.shape == (500, 2) and s.actions.shape == (500,)
    assert np.all(s.states >= low) and np.all(s.states < high)
    assert set(np.unique(s.actions)) == {0, 1, 2}  # a uniformly random action each
    # the text's velocities reach far beyond the env's +-0.07: the step clips them
    assert np.mean(np.abs(s.states[:, 1]) > 0.07) > 0.9
    assert np.all(np.abs(s.next_states[:, 1]) <= 0.07 + 1e-15)
    for state, a, nxt in zip(s.states, s.actions, s.next_states):
        assert np.array_equal(nxt, MountainCarEnv.next_state(state, ACTIONS[a]))
    # the default box is the env's state bounds
    d = collect(env, "random", 200, np.random.default_rng(2), env_seed=3)
    lo, hi = env.unwrapped.state_bounds
    assert np.all(d.states >= lo) and np.all(d.states <= hi)


def test_dynamics_practice_is_consecutive_random_action_steps():
    env = make_env(POLE)
    s = collect(env, "dynamics", 120, np.random.default_rng(0), env_seed=5)
    first = make_env(POLE).reset(seed=5)[0]
    assert np.array_equal(s.states[0], first)  # from the env's own start distribution
    for t in range(len(s)):
        assert np.array_equal(s.next_states[t], PoleBalancingEnv.next_state(s.states[t], FORCES[s.actions[t]]))
        if t + 1 < len(s):
            assert np.array_equal(s.states[t + 1], s.next_states[t])  # one episode, no restart
    # episodes restart after episode_steps (and on termination: mountain car's goal)
    r = collect_dynamics(make_env(POLE).unwrapped, 30, np.random.default_rng(0), env_seed=5, episode_steps=10)
    breaks = [t for t in range(29) if not np.array_equal(r.states[t + 1], r.next_states[t])]
    assert breaks == [9, 19]


def test_targets_are_next_state_or_state_change_exactly():
    rng = np.random.default_rng(4)
    s = PracticeSamples(rng.normal(size=(7, 3)), rng.integers(3, size=7), rng.normal(size=(7, 3)))
    assert np.array_equal(targets(s, "next"), s.next_states)
    assert np.array_equal(targets(s, "change"), s.next_states - s.states)
    with pytest.raises(ValueError, match="next.*change"):
        targets(s, "delta")


# --------------------------------------------------------------------------------------
# The practised basis
# --------------------------------------------------------------------------------------
def test_union_basis_keeps_each_input_once_in_order():
    a = np.array([[0.0, 1.0], [2.0, 3.0]])
    b = np.array([[2.0, 3.0], [4.0, 5.0], [0.0, 1.0]])
    basis, where = union_basis([a, b, np.zeros((0, 2))])
    assert np.array_equal(basis, [[0.0, 1.0], [2.0, 3.0], [4.0, 5.0]])
    assert [w.tolist() for w in where] == [[0, 1], [1, 2, 0], []]
    assert union_basis([np.zeros((0, 2))])[0].shape == (0, 2)


@pytest.fixture(scope="module")
def practised():
    """Mountain car practice on the text's box (small L)."""
    env = make_env(CAR)
    inputs = StateActionInputs(env)
    return inputs, practise(env, inputs, "random", "change", 150, 1.0, np.random.default_rng(7), env_seed=11,
                            box=TEXT_BOX)


def test_practised_basis_is_the_deduplicated_union_of_the_outputs_rvs(practised):
    inputs, p = practised
    assert len(p.models) == 2  # one RVM per state dimension
    rvs = np.vstack([m.relevance_vectors_ for m in p.models])
    assert len(np.unique(p.basis, axis=0)) == len(p.basis)  # no duplicate rows
    assert {r.tobytes() for r in p.basis} == {r.tobytes() for r in rvs}  # exactly the union
    for m, rows in zip(p.models, p.where):
        assert np.array_equal(p.basis[rows], m.relevance_vectors_)
    # every basis is a practice input (s, a), and each output fitted its own targets
    assert {r.tobytes() for r in p.basis} <= {r.tobytes() for r in p.inputs}
    assert np.array_equal(p.targets, p.samples.next_states - p.samples.states)
    metrics = p.metrics()
    assert metrics["practice_n_basis"] == len(p.basis) and metrics["practice_n_rv_sum"] == len(rvs)
    for d, m in enumerate(p.models):
        z = p.targets[:, d]
        assert metrics[f"practice_rmse_{d}"] == pytest.approx(np.sqrt(np.mean((m.predict(p.inputs) - z) ** 2)))
        assert metrics[f"practice_target_var_{d}"] == pytest.approx(np.var(z))
        assert metrics[f"practice_noise_var_{d}"] == pytest.approx(1.0 / m.beta_)
        assert metrics[f"practice_log_evidence_{d}"] == m.log_marginal_likelihood_


def test_initial_weights_are_the_mean_of_the_practised_predictors(practised):
    inputs, p = practised
    blend = FixedBasisBlend(UnionBlend(0.2), p.basis, p.weights, p.intercept)
    q0 = blend.initial_target(1.0, inputs.bounds_list())
    X = inputs.all_actions(np.array([[-0.5, 0.0], [0.3, 0.05], [-1.0, -1.5]]))
    expected = np.mean([m.predict(X) for m in p.models], axis=0)
    np.testing.assert_allclose(q0.predict(X), expected, rtol=1e-9, atol=1e-12)
    assert np.array_equal(q0.centres, p.basis)


def test_practice_is_deterministic_for_its_rng():
    env = make_env(POLE)
    inputs = StateActionInputs(env)
    one, two = (practise(env, inputs, "dynamics", "next", 40, 20.0, np.random.default_rng(3), env_seed=2)
                for _ in range(2))
    assert np.array_equal(one.basis, two.basis) and np.array_equal(one.weights, two.weights)
    assert one.metrics() == two.metrics()


# --------------------------------------------------------------------------------------
# fRVM-RL: w <- (1 - c) w_t + c w_{t+1}, bases fixed
# --------------------------------------------------------------------------------------
class _Fitted:
    """A stand-in for a fitted fRVM: its bases, weights and intercept."""

    def __init__(self, rv, coef, intercept):
        self.relevance_vectors_, self.coef_, self.intercept_ = np.asarray(rv, float), np.asarray(coef, float), intercept


def test_weight_update_against_a_hand_computation():
    basis = np.array([[0.0], [1.0]])
    blend = FixedBasisBlend(UnionBlend(0.2), basis, [1.0, 2.0], intercept=0.5)
    target = blend.initial_target(1.0, [[0.0], [1.0]])
    target = blend.apply(target, _Fitted(basis, [3.0, 5.0], 1.0))
    # by hand: 0.8 * 1 + 0.2 * 3 = 1.4, 0.8 * 2 + 0.2 * 5 = 2.6, 0.8 * 0.5 + 0.2 * 1 = 0.6
    np.testing.assert_allclose(target.weights, [1.4, 2.6], rtol=0, atol=1e-15)
    assert target.intercept == pytest.approx(0.6, abs=1e-15)
    assert np.array_equal(target.weights, (1 - 0.2) * np.array([1.0, 2.0]) + 0.2 * np.array([3.0, 5.0]))
    assert np.array_equal(target.centres, basis)
    with pytest.raises(ValueError, match="practised basis"):  # no basis is ever added
        blend.apply(target, _Fitted([[0.0], [0.5]], [1.0, 1.0], 0.0))


def _smoke_agent(experiment: str):
    from experiments.fig_6_3 import build_frvm_rl, practise_for

    cfg = app.compose_job([f"experiment={experiment}", "profile=smoke", f"arm={experiment}/frvm"])
    practised, _ = practise_for(cfg)
    return cfg, practised, build_frvm_rl(cfg, practised)


@pytest.mark.parametrize("experiment", ["fig_6_3", "fig_6_4"])
def test_frvm_rl_blends_every_minibatch_and_never_changes_its_bases(experiment):
    from sbrl.fa import FixedBasisRVM

    cfg, p, agent = _smoke_agent(experiment)
    c = float(cfg.agent.blend_c)
    assert isinstance(agent.fa, FixedBasisRVM) and np.array_equal(agent.fa.basis, p.basis)
    assert np.array_equal(agent.target.centres, p.basis) and np.array_equal(agent.target.weights, p.weights)
    for _ in range(3):
        w, b = agent.target.weights.copy(), agent.target.intercept
        metrics = agent.train(agent.collect())
        agent.exploration.advance()
        new = agent.last_model
        assert isinstance(new, FixedBasisRVM) and np.array_equal(new.relevance_vectors_, p.basis)
        assert metrics["accepted"] == 1.0 and metrics["n_rv"] == len(p.basis)  # no filter, no basis added
        assert np.array_equal(agent.target.centres, p.basis)  # the bases never change
        assert np.array_equal(agent.target.weights, (1 - c) * w + c * np.asarray(new.coef_))
        assert agent.target.intercept == (1 - c) * b + c * new.intercept_
    assert agent.transfer.transitions() is None  # nothing transferred


# --------------------------------------------------------------------------------------
# Bad input, determinism
# --------------------------------------------------------------------------------------
BAD = [
    (["practice=nosuch"], ["practice/nosuch", "random", "dynamics_change"]),
    (["agent.practice.mode=grid"], ["agent.practice.mode", "'grid'", "random", "dynamics"]),
    (["agent.practice.n_samples=0"], ["agent.practice.n_samples", ">= 1", "(got 0)"]),
    (["agent.practice.gamma=0"], ["agent.practice.gamma", "> 0"]),
    (["fa.gamma=-1"], ["fa.gamma", "> 0"]),
    (["agent.practice.target=delta"], ["agent.practice.target", "next", "change"]),
    (["agent.practice.state_low=[0.6,0]"], ["agent.practice.state_low", "below state_high"]),
    (["arm=fig_6_3/rvm", "practice=random"], ["practice", "FittedQConf"]),
    (["~practice"], ["agent.practice", "is missing", "dynamics_change"]),
]


@pytest.mark.parametrize("args,names", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_practice_config_is_a_one_line_error(args, names):
    with pytest.raises(app.ConfigError) as err:
        app.compose_job(["experiment=fig_6_3", *args])
    message = str(err.value)
    assert "\n" not in message
    for name in names:
        assert name in message


def test_bad_practice_value_on_the_command_line_creates_no_run(tmp_path):
    uri = store_uri(tmp_path)
    result = run_cli(["experiment=fig_6_4", "profile=smoke", "agent.practice.n_samples=0"], uri, tmp_path, timeout=120)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.returncode == 2 and len(lines) == 1 and "agent.practice.n_samples" in lines[0], result.stderr
    assert job_runs(uri, "fig-6.4") == []


def test_smoke_frvm_job_is_exactly_reproducible(tracking_store):
    args = ["experiment=fig_6_4", "profile=smoke", "arm=fig_6_4/frvm", "seed=1"]
    first = tracking.client().get_run(app.run_job(app.compose_job(args))).data.metrics
    second = tracking.client().get_run(app.run_job(app.compose_job(args + ["force=true"]))).data.metrics
    timing = {k for k in first if k.startswith("time_") or k == "fit_seconds"}
    assert {k: v for k, v in first.items() if k not in timing} == {k: v for k, v in second.items() if k not in timing}
    assert first["practice_n_basis"] > 0 and "final_n_active_rv" in first
