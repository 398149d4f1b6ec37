"""Minibatch RVM-RL (Algorithm 2): its heuristics, transfer and Bellman targets."""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf

from sbrl.agents.common import StateActionInputs, Transitions, make_env
from sbrl.agents.fitted_q import FittedQAgent
from sbrl.fa import RVM, load_npz
from sbrl.fa.target import KernelExpansion
from sbrl.heuristics import (AcceptAll, LatestSnapshot, NoTransfer, RelativeRMSEFilter, Replace, RMSEFilter,
                             SnapshotStore, UnionBlend)
from sbrl.policies import EpsilonGreedy, ExponentialDecay

MC = OmegaConf.create({"id": "sbrl/MountainCar-v0", "kwargs": {}})
BOUNDS = [[-1.2, -0.07, -1.0], [0.6, 0.07, 1.0]]


class HandMadeRVM:
    """A fitted RVM reduced to what the heuristics read: its RVs and weights."""

    def __init__(self, rvs, weights, intercept=0.0):
        self.relevance_vectors_ = np.asarray(rvs, dtype=float)
        self.coef_ = np.asarray(weights, dtype=float)
        self.intercept_ = intercept


def test_union_blend_unites_bases_and_blends_weights():
    target = KernelExpansion(0.1, BOUNDS)
    a, b, c = [-0.5, 0.0, 1.0], [0.1, 0.02, -1.0], [0.3, -0.01, 0.0]
    UnionBlend(1.0).apply(target, HandMadeRVM([a, b], [2.0, -1.0]))
    np.testing.assert_allclose(target.weights, [2.0, -1.0])  # c = 1: the new RVM exactly
    UnionBlend(0.25).apply(target, HandMadeRVM([b, c], [4.0, 8.0]))
    # RV(FA) ∪ RV(new) = {a, b, c};  w = 0.75 w_old + 0.25 w_new (0 where a side lacks it)
    np.testing.assert_allclose(target.centres, [a, b, c])
    np.testing.assert_allclose(target.weights, [0.75 * 2.0, 0.75 * -1.0 + 0.25 * 4.0, 0.25 * 8.0])
    # the expansion predicts Σ w k(x, c_i) with the RVMs' kernel
    x = np.array([[0.0, 0.01, 1.0]])
    kernel = target.kernel(x, target.centres)[0]
    assert target.predict(x)[0] == pytest.approx(kernel @ target.weights)


def test_union_blend_with_c_one_drops_bases_the_new_rvm_lacks():
    target = KernelExpansion(0.1, BOUNDS)
    UnionBlend(1.0).apply(target, HandMadeRVM([[0.0, 0.0, 0.0], [0.1, 0.0, 1.0]], [1.0, 2.0]))
    UnionBlend(1.0).apply(target, HandMadeRVM([[0.1, 0.0, 1.0]], [5.0]))
    np.testing.assert_allclose(target.centres, [[0.1, 0.0, 1.0]])  # "weights of discarded RVs become zero"
    np.testing.assert_allclose(target.weights, [5.0])


def test_filter_accepts_below_threshold_only():
    f, y = RMSEFilter(0.5), np.array([0.0, 100.0])
    assert f.accept(0.49, y) and not f.accept(0.5, y) and not f.accept(np.nan, y)
    assert AcceptAll().accept(1e9, y)
    with pytest.raises(ValueError):
        RMSEFilter(0.0)


def test_relative_filter_scales_with_the_spread_of_the_targets():
    f = RelativeRMSEFilter(0.5)
    small, large = np.array([-1.0, 1.0]), np.array([-100.0, 100.0])  # std 1 and 100
    assert f.accept(0.49, small) and not f.accept(0.5, small)
    assert f.accept(49.0, large) and not f.accept(50.0, large)
    assert not f.accept(0.0, np.ones(4))  # constant targets: nothing to explain


def test_discard_zero_keeps_only_the_new_rvms_bases():
    a, b, c = [-0.5, 0.0, 1.0], [0.1, 0.02, -1.0], [0.3, -0.01, 0.0]
    fade, zero = KernelExpansion(0.1, BOUNDS), KernelExpansion(0.1, BOUNDS)
    for target, blend in ((fade, UnionBlend(0.25)), (zero, UnionBlend(0.25, discarded="zero"))):
        UnionBlend(1.0).apply(target, HandMadeRVM([a, b], [2.0, -1.0]))
        blend.apply(target, HandMadeRVM([b, c], [4.0, 8.0]))
    np.testing.assert_allclose(fade.centres, [a, b, c])  # a fades: 0.75 * 2
    np.testing.assert_allclose(fade.weights, [1.5, 0.25, 2.0])
    np.testing.assert_allclose(zero.centres, [b, c])  # a, discarded by the new RVM, is gone
    np.testing.assert_allclose(zero.weights, [0.75 * -1.0 + 0.25 * 4.0, 0.25 * 8.0])
    with pytest.raises(ValueError):
        UnionBlend(0.5, discarded="keep")


def test_replace_makes_the_new_model_the_target():
    new = object()
    assert Replace().apply(None, new) is new


def test_snapshot_store_keeps_the_transitions_of_the_rvs():
    states = np.arange(10, dtype=float).reshape(5, 2)
    batch = Transitions(states, np.array([0, 1, 2, 0, 1]), np.arange(5.0), states + 1, np.zeros(5, bool))
    inputs = np.hstack([states, batch.actions[:, None].astype(float)])
    store = SnapshotStore()
    store.store(inputs[[3, 1]], inputs, batch)
    kept = store.transitions()
    np.testing.assert_array_equal(kept.rewards, [1.0, 3.0])
    np.testing.assert_array_equal(kept.states, states[[1, 3]])
    assert NoTransfer().transitions() is None


def test_accumulated_store_unites_every_stored_rvm_latest_keeps_the_last():
    states = np.arange(10, dtype=float).reshape(5, 2)
    batch = Transitions(states, np.array([0, 1, 2, 0, 1]), np.arange(5.0), states + 1, np.zeros(5, bool))
    inputs = np.hstack([states, batch.actions[:, None].astype(float)])
    accumulated, latest = SnapshotStore(), LatestSnapshot()
    for store in (accumulated, latest):
        store.store(inputs[[3, 1]], inputs, batch)
        # the next fit's pool holds the memory's rows too: a stored input is not stored twice
        pool = Transitions.concatenate([batch, store.transitions()])
        pool_inputs = np.hstack([pool.states, pool.actions[:, None].astype(float)])
        store.store(inputs[[1, 4]], pool_inputs, pool)
    np.testing.assert_array_equal(np.sort(accumulated.transitions().rewards), [1.0, 3.0, 4.0])
    np.testing.assert_array_equal(np.sort(latest.transitions().rewards), [1.0, 4.0])


def _agent(fa=None, **kwargs):
    return FittedQAgent(env_cfg=MC, fa=fa or RVM(gamma=0.1, bounds=BOUNDS, bias=False), filter=RMSEFilter(10.0),
                        blend=UnionBlend(1.0), transfer=SnapshotStore(), exploration=EpsilonGreedy(1.0, 0.1, factor=0.9),
                        rng=np.random.default_rng(0), env_seed=0, samples_per_minibatch=200, kernel_gamma=0.1, **kwargs)


def test_targets_are_the_bellman_targets():
    agent = _agent()
    UnionBlend(1.0).apply(agent.target, HandMadeRVM([[-0.5, 0.0, 1.0], [-0.2, 0.03, -1.0]], [-3.0, 2.0]))
    batch = agent.collect()
    batch.terminals[5] = True
    y = agent.bellman_targets(batch)
    q_next = agent.q_values(batch.next_states)
    expected = batch.rewards + 0.99 * q_next.max(axis=1)
    expected[5] = batch.rewards[5]  # y = r at a terminal state
    np.testing.assert_allclose(y, expected)
    # Q of each (s, a) is the expansion at the input (s, action value)
    inputs = StateActionInputs(make_env(MC))
    x = inputs.pairs(batch.next_states[:3], [0, 1, 2])
    np.testing.assert_allclose(q_next[np.arange(3), [0, 1, 2]], agent.target.predict(x))


def test_last_rvm_targets_take_q_from_the_last_accepted_rvm():
    agent = _agent(bellman_target="last_rvm")
    UnionBlend(1.0).apply(agent.target, HandMadeRVM([[-0.5, 0.0, 1.0]], [-3.0]))  # the FA: not used
    batch = agent.collect()
    np.testing.assert_allclose(agent.bellman_targets(batch), batch.rewards)  # no RVM accepted yet: Q = 0
    agent.train(batch)
    model = agent.last_accepted
    assert model is agent.last_model  # the filter (τ = 10) accepted it
    q = np.asarray(model.predict(agent.inputs.all_actions(batch.next_states))).reshape(len(batch), 3)
    expected = batch.rewards + 0.99 * np.where(batch.terminals, 0.0, q.max(axis=1))
    np.testing.assert_allclose(agent.bellman_targets(batch), expected)


def test_transfer_keeps_the_stored_rvs_as_the_next_models_initial_bases(monkeypatch):
    agent = _agent()
    agent.train(agent.collect())
    stored = agent.transfer.transitions()
    assert stored is not None and len(stored) == len(agent.target)
    stored_inputs = agent.inputs.pairs(stored.states, stored.actions)
    np.testing.assert_allclose(np.sort(stored_inputs, axis=0), np.sort(agent.target.centres, axis=0))

    seen = {}
    original = RVM.fit

    def spy(self, X, y, initial_basis=None, initial_targets=None):
        seen["initial_basis"], seen["initial_targets"] = initial_basis, initial_targets
        return original(self, X, y, initial_basis=initial_basis, initial_targets=initial_targets)

    monkeypatch.setattr(RVM, "fit", spy)
    expected_targets = agent.bellman_targets(stored)  # recomputed with the current target FA
    agent.train(agent.collect())
    np.testing.assert_allclose(seen["initial_basis"], stored_inputs)
    np.testing.assert_allclose(seen["initial_targets"], expected_targets)


def test_exponential_decay_schedules():
    per_minibatch = ExponentialDecay(1.0, 0.1, factor=0.9885)
    assert per_minibatch(0) == 1.0 and per_minibatch(10) == pytest.approx(0.9885**10)
    assert per_minibatch(1000) == 0.1  # the floor
    over_run = ExponentialDecay(1.0, 0.01, steps=500)
    assert over_run(500) == pytest.approx(0.01) and over_run(250) == pytest.approx(0.1)


def test_target_expansion_round_trips_through_npz(tmp_path):
    target = KernelExpansion(0.1, BOUNDS)
    UnionBlend(1.0).apply(target, HandMadeRVM([[-0.5, 0.0, 1.0]], [-3.0]))
    target.save_npz(tmp_path / "t.npz")
    again = load_npz(tmp_path / "t.npz")
    x = np.random.default_rng(0).uniform(-0.5, 0.5, size=(5, 3))
    np.testing.assert_allclose(again.predict(x), target.predict(x))
    empty = KernelExpansion(0.1, BOUNDS)
    empty.save_npz(tmp_path / "e.npz")
    assert len(load_npz(tmp_path / "e.npz")) == 0



def _logged_run(agent, n_minibatches):
    from sbrl.agents.fitted_q import run_fitted_q

    logged = {}
    run_fitted_q(agent, n_minibatches, np.array([[-0.5, 0.0]]), 50,
                 lambda step, metrics: logged.setdefault(step, {}).update(metrics), "steps")
    return logged


def test_the_run_records_the_filter_and_the_transfer():
    """Per minibatch: how many transferred RVs the new fit kept as RVs (they are rows len(X)..
    of its training data); per run: the filter's acceptance rate and the last minibatch it
    accepted (after which the policy is frozen)."""
    logged = _logged_run(_agent(), 3)  # τ = 10: every fit accepted
    assert [logged[m]["accepted"] for m in (1, 2, 3)] == [1.0, 1.0, 1.0]
    assert logged[3]["accept_rate"] == 1.0 and logged[3]["last_accepted"] == 3.0
    assert "transferred" not in logged[1]  # nothing stored before the first fit
    for m in (2, 3):
        assert logged[m]["transferred"] > 0
        assert 0 <= logged[m]["transferred_kept"] <= min(logged[m]["transferred"], logged[m]["new_rv"])

    agent = _agent()
    agent.filter = RMSEFilter(1e-9)  # rejects every fit: nothing accepted, nothing transferred
    logged = _logged_run(agent, 2)
    assert logged[2]["accept_rate"] == 0.0 and logged[2]["last_accepted"] == 0.0
    assert "transferred" not in logged[2]


def test_diverging_bellman_targets_stop_learning_and_are_recorded(monkeypatch):
    """A minibatch whose targets pass DIVERGED_FACTOR x max|r| / (1 - gamma) (or are not
    finite) stops learning: no fit from then on, the target FA unchanged, the minibatch
    recorded; a run that never passes the bound is unaffected."""
    from sbrl.agents.common import DIVERGED_FACTOR

    logged = _logged_run(_agent(), 2)
    assert [logged[m]["diverged"] for m in (1, 2)] == [0.0, 0.0] and logged[2]["diverged_minibatch"] == 0.0

    agent = _agent()
    agent.train(agent.collect())  # one ordinary minibatch: |r| = 1 in mountain car
    target = agent.target
    weights = target.weights.copy()
    bound = DIVERGED_FACTOR * 1.0 / (1.0 - agent.gamma)
    monkeypatch.setattr(agent, "bellman_targets", lambda batch: np.full(len(batch), 1.01 * bound))
    fits = []
    monkeypatch.setattr(RVM, "fit", lambda self, *a, **k: fits.append(1))
    metrics = agent.train(agent.collect())
    assert metrics["diverged"] == 1.0 and metrics["accepted"] == 0.0 and np.isnan(metrics["train_rmse"])
    assert agent.diverged_at == 2 and fits == []
    assert agent.target is target and np.array_equal(agent.target.weights, weights)
    monkeypatch.setattr(agent, "bellman_targets", lambda batch: np.zeros(len(batch)))  # sane again: still stopped
    assert agent.train(agent.collect())["diverged"] == 1.0 and fits == [] and agent.diverged_at == 2

    fresh = _agent()
    monkeypatch.setattr(fresh, "bellman_targets", lambda batch: np.full(len(batch), np.nan))
    assert fresh.train(fresh.collect())["diverged"] == 1.0 and fresh.diverged_at == 1
