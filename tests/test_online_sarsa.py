"""Online RVM-RL (Algorithm 1): TD targets, the RV-target refresh, learning the two-state
problem, determinism, the moRVM layout, the evaluation helpers and the config checks."""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf

from sbrl.agents.online_sarsa import OnlineSARSAAgent, count_bases, td_target
from sbrl.fa import MultiOutputRVM, OnlineRVM
from sbrl.policies import EpsilonGreedy
from sbrl.seeding import child_seed, rng

TWO_STATE = OmegaConf.create({"id": "sbrl/TwoState-v0", "kwargs": {}})
MARBLE = OmegaConf.create({"id": "sbrl/Marble-v0", "kwargs": {}})


def two_state_agent(seed=0, buffer_size=4, n_episodes=30, **kw):
    fa = OnlineRVM(buffer_size=buffer_size, gamma=1.0, bounds=[[0, 0], [1, 1]])
    return OnlineSARSAAgent(TWO_STATE, fa, EpsilonGreedy(1.0, 0.01, steps=n_episodes), rng(seed, "exploration"),
                            child_seed(seed, "env"), **kw)


# --------------------------------------------------------------------------------------
# The TD target of section 3.2
# --------------------------------------------------------------------------------------
def test_td_targets_by_hand():
    q_next = np.array([2.0, 5.0, -1.0])
    assert td_target(1.0, q_next, 0, 0.5) == pytest.approx(1.0 + 0.5 * 2.0)  # SARSA: Q(s', a') of the a' taken
    assert td_target(1.0, q_next, 2, 0.5) == pytest.approx(1.0 - 0.5)
    assert td_target(1.0, q_next, 0, 0.5, rule="q_learning") == pytest.approx(1.0 + 0.5 * 5.0)  # max_a Q(s', a)
    assert td_target(1.0, q_next, 0, 0.5, terminal=True) == 1.0
    with pytest.raises(ValueError, match="rule"):
        td_target(1.0, q_next, 0, 0.5, rule="expected_sarsa")


class RecordingFA:
    """A stand-in FA with a fixed Q table over the two-state inputs that records updates."""

    def __init__(self, table):
        self.table = np.asarray(table, dtype=float)  # table[s, a]
        self.calls = []

    def get_params(self, deep=False):
        return {}

    def predict(self, X):
        X = np.asarray(X, dtype=float)
        return self.table[X[:, 0].astype(int), X[:, 1].astype(int)]

    def partial_fit(self, X, y, refresh_targets=False):
        self.calls.append((np.asarray(X, dtype=float).copy(), list(y), refresh_targets))
        return self


@pytest.mark.parametrize("rule", ["sarsa", "q_learning"])
def test_each_sample_is_one_refreshing_update_with_the_td_target(rule):
    table = [[3.0, 7.0], [11.0, 5.0]]
    fa = RecordingFA(table)
    agent = OnlineSARSAAgent(TWO_STATE, fa, EpsilonGreedy(1.0, 1.0, factor=1.0), rng(1, "exploration"),
                             child_seed(1, "env"), discount=0.5, rule=rule)
    agent.run_episode(12)
    assert len(fa.calls) == 12 and all(refresh for _, _, refresh in fa.calls)
    inputs = [x[0] for x, _, _ in fa.calls]
    for (x, (y,), _), x_next in zip(fa.calls, inputs[1:]):
        s, a = int(x[0, 0]), int(x[0, 1])
        r = 0.0 if s == a else 1.0
        s2 = s if a == 0 else 1 - s
        assert int(x_next[0]) == s2  # the next update starts where this one arrived
        # SARSA bootstraps on the action actually taken next; Q-learning on the best one
        bootstrap = table[s2][int(x_next[1])] if rule == "sarsa" else max(table[s2])
        assert y == pytest.approx(r + 0.5 * bootstrap)


def test_rv_targets_are_refreshed_to_the_current_estimates_before_training():
    fa = OnlineRVM(buffer_size=4, gamma=1.0, bounds=[[0, 0], [1, 1]])
    agent = OnlineSARSAAgent(TWO_STATE, fa, EpsilonGreedy(1.0, 1.0, factor=1.0), rng(0, "exploration"), 0)
    fa.partial_fit([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]], [1.0, 5.0, 9.0])
    stored_before = fa.stored_X_.copy()
    estimates = fa.predict(stored_before)
    assert not np.allclose(estimates, fa.stored_t_)  # a regularised fit: stale targets differ
    agent.update(np.array([1.0]), 1, 4.0)  # x = (1, 1), y = 4
    for x, t in zip(fa.stored_X_, fa.stored_t_):
        old = np.flatnonzero(np.all(stored_before == x, axis=1))
        if len(old):  # an old sample keeps the estimate it was refreshed to, not its TD target
            assert t == pytest.approx(estimates[old[0]])
        else:
            assert np.array_equal(x, [1.0, 1.0]) and t == pytest.approx(4.0)
    without = OnlineRVM(buffer_size=4, gamma=1.0, bounds=[[0, 0], [1, 1]])
    without.partial_fit([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]], [1.0, 5.0, 9.0])
    OnlineSARSAAgent(TWO_STATE, without, EpsilonGreedy(1.0, 1.0, factor=1.0), rng(0, "exploration"), 0,
                     refresh_targets=False).update(np.array([1.0]), 1, 4.0)
    kept = [t for x, t in zip(without.stored_X_, without.stored_t_) if not np.array_equal(x, [1.0, 1.0])]
    assert set(np.round(kept, 9)) <= {1.0, 5.0, 9.0}  # no refresh: the original targets


# --------------------------------------------------------------------------------------
# Learning, determinism
# --------------------------------------------------------------------------------------
def test_borvm_rl_learns_the_two_state_optimal_policy():
    agent = two_state_agent(seed=0)
    rewards = [agent.run_episode(30)["reward"] for _ in range(30)]
    # optimal: a = 1 - s (switch out of state 0, stay in state 1), 1 reward per step
    assert list(agent.greedy_actions(np.array([[0.0], [1.0]]))) == [1, 0]
    q = agent.q_values(np.array([[0.0], [1.0]]))
    assert q[0, 1] > q[0, 0] and q[1, 0] > q[1, 1]
    assert np.mean(rewards[-5:]) > 0.9 > np.mean(rewards[:3])
    assert 0 < count_bases(agent.fa) <= 4 + 4  # a handful of RVs (4 distinct inputs) + the buffer bound


def test_same_seed_same_run_other_seed_differs():
    def trace(seed):
        agent = two_state_agent(seed=seed, n_episodes=5)
        out = [agent.run_episode(15)["reward"] for _ in range(5)]
        return out, agent.q_values(np.array([[0.0], [1.0]]))

    (r1, q1), (r2, q2) = trace(3), trace(3)
    assert r1 == r2 and np.array_equal(q1, q2)
    r3, q3 = trace(4)
    assert r3 != r1 or not np.array_equal(q3, q1)


def test_exploration_decays_once_per_episode():
    agent = two_state_agent(n_episodes=4)
    used = [agent.run_episode(3)["exploration"] for _ in range(5)]
    assert used[0] == 1.0 and used[4] == pytest.approx(0.01)
    assert np.allclose(np.diff(np.log(used[:5])), np.log(0.01) / 4)


def test_morvm_layout_updates_only_the_action_taken():
    fa = MultiOutputRVM(n_outputs=3, buffer_size=2, gamma=10.0, bounds=[[-5, -10], [5, 10]])
    agent = OnlineSARSAAgent(MARBLE, fa, EpsilonGreedy(1.0, 1.0, factor=1.0), rng(0, "exploration"), 0)
    assert agent.layout == "per_action"
    agent.update(np.array([0.5, 0.0]), 2, 3.0)
    seen = [getattr(est, "n_samples_seen_", 0) for est in fa.estimators_]
    assert seen == [0, 0, 1]
    q = agent.q_values(np.array([[0.5, 0.0], [4.0, 0.0]]))
    assert q.shape == (2, 3) and q[0, 2] > 1.0 and np.all(q[:, :2] == 0.0)  # untouched outputs: prior mean 0
    with pytest.raises(ValueError, match="n_outputs"):
        OnlineSARSAAgent(MARBLE, MultiOutputRVM(n_outputs=2), EpsilonGreedy(1.0, 1.0, factor=1.0), rng(0, "e"), 0)


# --------------------------------------------------------------------------------------
# Evaluation helpers and configs
# --------------------------------------------------------------------------------------
def test_tabular_evaluation_by_dynamic_programming():
    from experiments._online import TabularEvaluation
    from sbrl.agents.common import make_env

    ev = TabularEvaluation(make_env(TWO_STATE), horizon=10)
    assert ev.optimal_reward == pytest.approx(1.0)
    best = ev(lambda s: np.eye(2)[1 - s[:, 0].astype(int)])  # a = 1 - s
    assert best == {"greedy_reward": 1.0, "optimal_fraction": 1.0}
    stay = ev(lambda s: np.tile([1.0, 0.0], (len(s), 1)))  # always a = 0: 0 in state 0, 1 in state 1
    assert stay["greedy_reward"] == pytest.approx(0.5) and stay["optimal_fraction"] == 0.5

    chain = make_env(OmegaConf.create({"id": "sbrl/Chain-v0", "kwargs": {"n_states": 5}}))
    ev = TabularEvaluation(chain, horizon=4)  # b = 2: only s = 0 rewarded, ends absorbing
    # from s = -2, 2: 0; from -1, 1: 3 of 4 steps; from 0: 4 of 4
    assert ev.optimal_returns.tolist() == [0.0, 3.0, 4.0, 3.0, 0.0]


@pytest.mark.parametrize("override,key", [
    ("agent.rule=td_lambda", "agent.rule"),
    ("agent.n_episodes=0", "agent.n_episodes"),
    ("agent.kind=offline", "agent.kind"),
    ("fa.beta_init=-1", "fa.beta_init"),
    ("fa.buffer_size=-2", "fa.buffer_size"),
])
def test_bad_values_name_their_key(override, key):
    from sbrl import app

    with pytest.raises(app.ConfigError) as err:
        app.compose_job(["experiment=fig_3_2", override])
    assert str(err.value).startswith(key + " ") and "\n" not in str(err.value)


def test_a_diverging_td_target_stops_learning_and_is_recorded():
    """A target beyond DIVERGED_FACTOR x max|r| / (1 - gamma) (or not finite) is TD divergence:
    the FA is not trained on it or on anything after it, and the sample is recorded."""
    from experiments._online import build_agent
    from sbrl.agents.online_sarsa import DIVERGED_FACTOR
    from sbrl.app import compose_job

    agent = build_agent(compose_job(["experiment=fig_3_3", "profile=smoke"]))
    calls = []
    agent.fa.partial_fit = lambda *a, **k: calls.append(a)
    state = np.array([3.0])
    agent.update(state, 0, 1e12)  # no reward seen yet: no bound, only finiteness
    assert len(calls) == 1 and agent.diverged_at is None
    agent.max_abs_reward, agent.samples = 1.0, 7
    bound = DIVERGED_FACTOR / (1.0 - agent.discount)
    agent.update(state, 0, 0.99 * bound)
    assert len(calls) == 2 and agent.diverged_at is None
    agent.update(state, 0, -1.01 * bound)
    assert len(calls) == 2 and agent.diverged_at == 7
    agent.update(state, 0, 0.5)  # learning has stopped for good
    assert len(calls) == 2 and agent.diverged_at == 7
    fresh = build_agent(compose_job(["experiment=fig_3_3", "profile=smoke"]))
    fresh.fa.partial_fit = lambda *a, **k: calls.append(a)
    fresh.update(state, 0, float("nan"))
    assert len(calls) == 2 and fresh.diverged_at == 0
