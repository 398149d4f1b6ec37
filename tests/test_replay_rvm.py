"""sbrl.agents.replay_rvm: one-FA RVM-RL with relevant experience replay (§5.2.1, Figure 5.1)."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from sbrl.action_search import GradientSearch, RVSampling, rv_actions
from sbrl.agents.common import Transitions
from sbrl.agents.replay_rvm import ReplayRVMAgent, run_episodes
from sbrl.fa import RVM
from sbrl.fa.blended import BlendedRVM
from sbrl.fa.nn import MLPQNetwork
from sbrl.heuristics import AcceptAll, LatestSnapshot, NoTransfer, Replace, RMSEFilter, SnapshotStore, UnionBlend
from sbrl.kernels import ProductKernel, RBFKernel
from sbrl.policies import EpsilonGreedy


class ReachEnv(gym.Env):
    """A point x ∈ [0, 1] pushed by two opposing 'muscles' a ∈ [0, 1]²: x ← clip(x + 0.3(a₀ − a₁));
    start x = 0.1, goal x ≥ 0.8 (+1, terminal), −0.01 per step otherwise."""

    observation_space = spaces.Box(0.0, 1.0, (1,), np.float64)
    action_space = spaces.Box(0.0, 1.0, (2,), np.float64)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = 0.1
        return np.array([self.x]), {}

    def step(self, a):
        a = np.clip(np.asarray(a, dtype=float), 0.0, 1.0)
        self.x = float(np.clip(self.x + 0.3 * (a[0] - a[1]), 0.0, 1.0))
        done = self.x >= 0.8
        return np.array([self.x]), (1.0 if done else -0.01), done, False, {}


C = 0.6


def rvm_agent(seed=0, search=None, transfer=None, batch="episode", discarded="zero", **kw):
    kernel = ProductKernel([RBFKernel(1.0, bounds=([0.0], [1.0])), RBFKernel(1.0, bounds=([0.0, 0.0], [1.0, 1.0]))],
                           dims=[[0], [1, 2]])
    return ReplayRVMAgent(ReachEnv(), RVM(kernel=kernel, max_iter=100, tol=1e-5), search or RVSampling(),
                          EpsilonGreedy(1.0, 0.05, steps=8), RMSEFilter(1.0), UnionBlend(C, discarded=discarded),
                          transfer or LatestSnapshot(), rng=np.random.default_rng(seed), env_seed=seed,
                          max_episode_steps=15, batch=batch, **kw)


def nn_agent(seed=0):
    net = MLPQNetwork(hidden=(6,), scg_iterations=5, bounds=([0.0] * 3, [1.0] * 3), random_state=seed)
    return ReplayRVMAgent(ReachEnv(), net, GradientSearch(max_iter=5, start="previous"), EpsilonGreedy(1.0, 0.05, steps=8),
                          AcceptAll(), Replace(), NoTransfer(), rng=np.random.default_rng(seed), env_seed=seed,
                          max_episode_steps=15, warm_start=True)


def inputs_of(t: Transitions) -> set:
    """The [s, a] inputs of stored transitions (an empty memory is None)."""
    return set() if t is None else {row.tobytes() for row in np.hstack([t.states, t.actions])}


def test_same_seed_same_run():
    runs = [run_episodes(rvm_agent(seed=3), 8, lambda e, m: None) for _ in range(2)]
    strip = [[{k: v for k, v in m.items() if not k.startswith("time")} for m in run] for run in runs]
    assert strip[0] == strip[1]
    a, b = rvm_agent(seed=3), rvm_agent(seed=3)
    for ag in (a, b):
        run_episodes(ag, 6, lambda e, m: None)
    np.testing.assert_array_equal(a.q.relevance_vectors_, b.q.relevance_vectors_)
    np.testing.assert_array_equal(a.q.coef_, b.q.coef_)
    other = run_episodes(rvm_agent(seed=4), 8, lambda e, m: None)
    assert [m["steps"] for m in other] != [m["steps"] for m in runs[0]] or \
        [m["total_reward"] for m in other] != [m["total_reward"] for m in runs[0]]


def test_replayed_samples_are_the_previous_fits_rvs_and_the_fa_is_the_blend():
    agent = rvm_agent(seed=0)  # (a seed whose first episodes reach the goal: non-constant targets)
    logged = []
    previous_rvs = None
    for episode in range(1, 9):
        w_old = dict(zip((r.tobytes() for r in agent.q.relevance_vectors_), agent.q.coef_))
        b_old = agent.q.intercept_
        metrics = agent.run_episode()
        logged.append(metrics)
        if previous_rvs is None:
            assert agent.last_replay is None  # nothing stored before the first fit
        else:
            assert inputs_of(agent.last_replay) == previous_rvs  # exactly the last accepted fit's RVs
        model = agent.last_model
        if metrics["accepted"]:
            new_rvs = {r.tobytes() for r in model.relevance_vectors_}
            assert inputs_of(agent.transfer.transitions()) == new_rvs
            # one RVM: its bases are the new fit's RVs, w = (1 − c) w_old + c w_new (Algorithm 2)
            assert {r.tobytes() for r in agent.q.relevance_vectors_} == new_rvs
            for row, w_new in zip(model.relevance_vectors_, model.coef_):
                i = [r.tobytes() for r in agent.q.relevance_vectors_].index(row.tobytes())
                assert agent.q.coef_[i] == pytest.approx((1 - C) * w_old.get(row.tobytes(), 0.0) + C * w_new)
            assert agent.q.intercept_ == pytest.approx((1 - C) * b_old + C * model.intercept_)
            previous_rvs = new_rvs
            assert metrics["n_rv"] == len(new_rvs)
            assert metrics["n_rv_actions"] == len(rv_actions(agent.q, 2))
    assert any(m["replayed"] > 0 for m in logged)
    for key in ("steps", "total_reward", "n_rv", "n_rv_actions", "time_action_selection_per_step", "time_fit",
                "accepted", "epsilon"):
        assert key in logged[-1]
    assert [m["epsilon"] for m in logged] == sorted((m["epsilon"] for m in logged), reverse=True)


def test_replayed_targets_are_recomputed_with_the_current_q():
    agent = rvm_agent(seed=0)
    run_episodes(agent, 3, lambda e, m: None)
    memory = agent.transfer.transitions()
    assert memory is not None
    y = agent.bellman_targets(memory)
    future = RVSampling(agent.search.box).max_q(agent.q, memory.next_states)
    np.testing.assert_allclose(y, memory.rewards + 0.99 * np.where(memory.terminals, 0.0, future))
    assert np.all(y[memory.terminals] == memory.rewards[memory.terminals])


def test_accumulated_memory_and_fade_blend():
    """Chapter 4's readings: the memory accumulates every accepted fit's RVs, and the one
    RVM keeps (fading) the bases a new fit dropped."""
    agent = rvm_agent(seed=0, transfer=SnapshotStore(), discarded="fade")
    stored = []
    for _ in range(6):
        agent.run_episode()
        stored.append(inputs_of(agent.transfer.transitions()))
    assert isinstance(agent.q, BlendedRVM)
    assert all(a <= b for a, b in zip(stored, stored[1:]))  # the memory only grows
    assert inputs_of(agent.transfer.transitions()) >= {r.tobytes() for r in agent.last_model.relevance_vectors_}


def test_fixed_step_batches():
    agent = rvm_agent(seed=0, batch=5)
    history = run_episodes(agent, 4, lambda e, m: None)
    total_steps = sum(m["steps"] for m in history)
    assert sum(m["n_fits"] for m in history) == total_steps // 5


def test_gradient_search_over_the_rvm():
    agent = rvm_agent(seed=0, search=GradientSearch(max_iter=3))
    history = run_episodes(agent, 3, lambda e, m: None)
    assert all(m["n_fits"] == 1 for m in history)


def test_network_arm_with_gradient_search_is_deterministic():
    runs = []
    for _ in range(2):
        agent = nn_agent(seed=5)
        history = run_episodes(agent, 5, lambda e, m: None)
        runs.append(([m["steps"] for m in history], [m["total_reward"] for m in history], agent.q.get_weights()))
        assert "n_rv" not in history[-1] and agent.q is agent.fa
    assert runs[0][:2] == runs[1][:2]
    np.testing.assert_array_equal(runs[0][2], runs[1][2])


def test_octopus_arm_few_steps():
    """The chapter's env: 88 state + 30 action inputs, product kernel state × action."""
    env = gym.make("sbrl/OctopusArm-v0", disable_env_checker=True)
    low, high = env.unwrapped.state_bounds
    kernel = ProductKernel([RBFKernel(10.0, bounds=(list(low), list(high))), RBFKernel(10.0, bounds=([0.0] * 30, [1.0] * 30))],
                           dims=[list(range(88)), list(range(88, 118))])
    agent = ReplayRVMAgent(env, RVM(kernel=kernel, max_iter=20), RVSampling(), EpsilonGreedy(0.5, 0.5, factor=1.0),
                           RMSEFilter(10.0), UnionBlend(0.6, discarded="zero"), LatestSnapshot(),
                           rng=np.random.default_rng(0), max_episode_steps=6, env_seed=0)
    # a starting one RVM with three random RVs, so that the targets vary and the fit keeps bases
    rng = np.random.default_rng(1)
    start = np.hstack([np.tile(env.reset(seed=0)[0], (3, 1)), rng.uniform(0, 1, (3, 30))])
    agent.q.set(start, np.array([1.0, -0.5, 0.8]))
    history = run_episodes(agent, 2, lambda e, m: None)
    assert [m["steps"] for m in history] == [6.0, 6.0]
    assert history[-1]["n_rv"] >= 1 and history[-1]["n_rv_actions"] >= 1
    assert agent.q.relevance_vectors_.shape[1] == 118
    assert agent.last_replay is not None  # the first fit's RVs were replayed in the second
