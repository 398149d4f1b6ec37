"""The actor-critic online-SVR agent (Table 4.1): TD targets, SV bookkeeping, determinism."""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf

from sbrl import app
from sbrl.agents.common import fixed_start_states
from sbrl.agents.svr_actor_critic import SVRActorCriticAgent, SVRParams, run_svr_actor_critic
from sbrl.policies import Softmax

ENV = OmegaConf.create({"id": "sbrl/MountainCar-v0", "kwargs": {}})


def make_agent(seed=0, max_samples=50, gamma=0.9, beta=0.5, eps_critic=0.1):
    return SVRActorCriticAgent(
        ENV, critic=SVRParams(C=10.0, epsilon=eps_critic, gamma=10.0), actor=SVRParams(C=1.0, epsilon=0.05, gamma=10.0),
        exploration=Softmax(1.0, 0.1, factor=0.9), rng=np.random.default_rng(seed), env_seed=seed,
        gamma=gamma, actor_step=beta, max_samples=max_samples)


def test_critic_and_actor_regress_the_hand_computed_td_targets():
    gamma, beta, eps = 0.9, 0.5, 0.1
    agent = make_agent(gamma=gamma, beta=beta, eps_critic=eps)
    s0, s1, s2 = np.array([-0.5, 0.0]), np.array([-0.49, 0.01]), np.array([-0.47, 0.02])

    # Empty critic: V = 0, so y = r + γ·0 = −1 and δ = −1.
    delta = agent.update(s0, 2, -1.0, s1, terminal=False)
    assert delta == pytest.approx(-1.0)
    np.testing.assert_allclose(agent.critic.y_, [-1.0])
    # One sample and Σθ = 0 force θ = 0: AOSVR moves only b until the sample is on the tube's
    # edge, h = f − y = +ε, so V ≡ −1 + ε everywhere.
    assert agent.critic.intercept_ == pytest.approx(-1.0 + eps)
    np.testing.assert_allclose(agent.values(np.array([s1, s2])), -1.0 + eps)
    # The actor regresses p(s0, a) + β δ = 0 + 0.5 · (−1) at the pair (s0, a = +1).
    np.testing.assert_allclose(agent.actor.y_, [-beta])
    np.testing.assert_allclose(agent.actor.X_, [[-0.5, 0.0, 1.0]])

    # Second step, by hand: y = −1 + γ V(s2) = −1 + 0.9 (−0.9) = −1.81; δ = y − V(s1) = −0.91.
    y = -1.0 + gamma * (-1.0 + eps)
    delta = agent.update(s1, 0, -1.0, s2, terminal=False)
    assert agent.critic.y_[-1] == pytest.approx(y) == pytest.approx(-1.81)
    assert delta == pytest.approx(y - (-1.0 + eps)) == pytest.approx(-0.91)

    # At the goal the value after termination is 0: y = r.
    assert agent.td_target(0.0, s2, terminal=True) == 0.0
    agent.update(s2, 2, 0.0, np.array([0.5, 0.03]), terminal=True)
    assert agent.critic.y_[-1] == 0.0


def test_sv_counts_are_never_negative_and_match_the_svrs():
    agent = make_agent(max_samples=25)
    totals = []
    for _ in range(4):
        metrics = agent.collect(60)  # 240 steps through a 25-sample window: forgetting runs
        agent.exploration.advance()
        for name, svr in (("critic", agent.critic), ("actor", agent.actor)):
            n = metrics[f"n_sv_{name}"]
            assert 0 <= n <= svr.n_samples_ <= 25
            assert n == svr.n_support_ == np.count_nonzero(svr.coef_)
            # support vectors = margin set S ∪ error set E (Ma et al. 2003)
            assert n == len(svr.margin_support_) + len(svr.error_support_)
            assert len(svr.remaining_) == svr.n_samples_ - n
        assert metrics["n_sv"] == metrics["n_sv_critic"] + metrics["n_sv_actor"]
        totals.append(metrics["n_sv"])
    # Early TD targets (V starts at 0, r = -1) lie outside the tubes: support vectors appear.
    # (Later they may all vanish: with gamma = 0.9 and no goal reached, a constant V = -10
    # satisfies every TD target within epsilon.)
    assert max(totals) > 0


def _smoke_run(seed):
    cfg = app.compose_job(["experiment=table_4_1", "profile=smoke", f"seed={seed}"])
    agent = SVRActorCriticAgent.from_config(cfg)
    starts = fixed_start_states(cfg.env, cfg.evaluation.n_start_states, seed=cfg.evaluation.start_seed)
    logged = []
    run_svr_actor_critic(agent, int(cfg.agent.n_minibatches), int(cfg.agent.samples_per_minibatch), starts,
                         cfg.evaluation.max_steps, lambda step, m: logged.append((step, dict(m))))
    drop = lambda m: {k: v for k, v in m.items() if not k.startswith("time_") and k != "learn_seconds"}
    return [(step, drop(m)) for step, m in logged], agent


def test_same_seed_same_numbers_at_smoke_scale():
    first, agent = _smoke_run(0)
    second, again = _smoke_run(0)
    assert first == second
    np.testing.assert_array_equal(agent.critic.coef_, again.critic.coef_)
    other, _ = _smoke_run(1)
    assert other != first
    counts = [m["n_sv"] for _, m in first if "n_sv" in m]
    assert len(counts) == 4 and counts[0] == 0 and all(c >= 0 for c in counts)


@pytest.mark.parametrize("override, key", [("agent.critic.C=-1", "agent.critic.C"),
                                           ("agent.actor.epsilon=-0.1", "agent.actor.epsilon"),
                                           ("agent.max_samples=0", "agent.max_samples"),
                                           ("agent.actor_step=0", "agent.actor_step")])
def test_bad_config_value_names_the_key(override, key):
    with pytest.raises(app.ConfigError, match=key):
        app.compose_job(["experiment=table_4_1", override])


def test_a_repeated_input_keeps_only_its_newest_target():
    gamma, eps = 0.9, 0.1
    agent = make_agent(gamma=gamma, eps_critic=eps)
    wall = np.array([-1.2, 0.0])  # mountain car's left wall: this state repeats exactly
    agent.update(wall, 0, -1.0, wall, terminal=False)  # y = -1, then V = -1 + eps
    agent.update(wall, 0, -1.0, wall, terminal=False)  # y = -1 + gamma (-1 + eps) replaces it
    assert agent.critic.n_samples_ == 1 and agent.actor.n_samples_ == 1
    assert agent.critic.y_[0] == pytest.approx(-1.0 + gamma * (-1.0 + eps))


def test_a_failed_incremental_step_rebuilds_the_svr_without_the_sample(monkeypatch):
    agent = make_agent()
    states = [np.array([-0.5 + 0.05 * i, 0.01 * i]) for i in range(4)]
    for s, s2 in zip(states, states[1:]):
        agent.update(s, 1, -1.0, s2, terminal=False)
    X, y = agent.critic.X_, agent.critic.y_
    original = type(agent.critic).partial_fit

    def failing_once(self, x, target):
        monkeypatch.setattr(type(self), "partial_fit", original)
        original(self, x, target)  # the sample enters, then the bookkeeping "fails"
        raise np.linalg.LinAlgError("singular")

    monkeypatch.setattr(type(agent.critic), "partial_fit", failing_once)
    agent._add(agent.critic, np.array([0.1, 0.05]), -3.0)
    assert agent.dropped_samples == 1
    np.testing.assert_array_equal(agent.critic.X_, X)
    np.testing.assert_allclose(agent.critic.y_, y)
