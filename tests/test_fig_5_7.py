"""fig-5.7's transfer: the union of two single-goal agents' RVs, and the per-goal verdict statistic.

(The smoke run and report of fig_5_7 are in tests/test_harness.py, as for every experiment.)"""

import numpy as np
import pytest

from experiments.fig_5_7 import per_goal_share
from sbrl.agents.common import Transitions
from sbrl.agents.replay_rvm import merge_transferred
from sbrl.fa.blended import BlendedRVM
from sbrl.heuristics import LatestSnapshot
from sbrl.kernels import RBFKernel


class _Agent:
    """What merge_transferred reads of a trained agent: its one RVM and its snapshot memory."""

    def __init__(self, q, memory):
        self.q, self.transfer = q, LatestSnapshot()
        self.transfer.memory = memory


def _model(centres, weights, intercept=0.0):
    q = BlendedRVM(RBFKernel(gamma=2.0), centres.shape[1])
    q.set(centres, weights, intercept)
    return q


def _memory(n, d_s=2, d_a=1, offset=0.0):
    s = np.arange(n * d_s, dtype=float).reshape(n, d_s) + offset
    return Transitions(s, np.full((n, d_a), 0.5), np.full(n, -0.01), s + 1, np.zeros(n, bool))


def test_the_union_of_disjoint_rv_sets_adds_their_q():
    rng = np.random.default_rng(0)
    up = _model(rng.normal(size=(3, 3)), rng.normal(size=3))
    down = _model(rng.normal(size=(4, 3)) + 5, rng.normal(size=4))
    q, memory = merge_transferred([_Agent(up, _memory(3)), _Agent(down, _memory(4, offset=100))])
    X = rng.normal(size=(6, 3))
    # no shared basis: Q = sum over both sets, each with the weight it learned
    np.testing.assert_allclose(q.predict(X), up.predict(X) + down.predict(X), rtol=1e-12)
    assert len(q) == 7 and len(memory) == 7
    np.testing.assert_array_equal(memory.states[3:], _memory(4, offset=100).states)


def test_the_merged_bias_is_the_mean_and_an_empty_memory_is_none():
    a = _model(np.zeros((1, 2)), np.ones(1), intercept=1.0)
    b = _model(np.ones((1, 2)), np.ones(1), intercept=3.0)
    q, memory = merge_transferred([_Agent(a, None), _Agent(b, None)])
    assert q.intercept_ == 2.0 and memory is None


def test_merge_refuses_agents_without_rvs():
    with pytest.raises(ValueError, match="one-RVM agents"):
        merge_transferred([_Agent(None, None)])


def test_start_from_sets_the_model_and_the_memory_and_checks_the_width():
    from experiments.fig_5_5 import build_agent
    from sbrl.app import compose_job

    agent = build_agent(compose_job(["experiment=fig_5_7", "profile=smoke"]))
    # the goal in the input, as fig-5.7's agents have it: 88 + 2 state values, 30 actions
    assert agent.state_dim + agent.action_dim == 120
    memory = _memory(2, d_s=90, d_a=30)
    q = _model(np.zeros((2, 120)), np.ones(2))
    agent.start_from(q, memory)
    assert agent.q is q and agent.transfer.transitions() is memory
    with pytest.raises(ValueError, match="118 inputs"):
        agent.start_from(_model(np.zeros((1, 118)), np.ones(1)), None)


def test_bad_transfer_tasks_are_a_one_line_config_error():
    from sbrl.app import ConfigError, compose_job

    with pytest.raises(ConfigError, match="transfer_tasks"):
        compose_job(["experiment=fig_5_7", "profile=smoke", "agent.transfer_tasks=[[4,2,1]]"])


def test_per_goal_share_counts_each_goal_apart():
    goal_y = np.tile([2.0, -2.0], (2, 5))  # 2 runs, 10 episodes alternating
    reached = np.zeros((2, 10))
    reached[0, 0::2] = 1                      # run 0 reaches (4, 2) always, (4, -2) never
    reached[1, :] = 1                         # run 1 reaches both
    reached[1, 9] = 0                         # ... except the last (4, -2) episode
    share = per_goal_share(reached, goal_y, slice(0, 10))  # columns: y = -2, then y = 2
    np.testing.assert_allclose(share, [[0.0, 1.0], [0.8, 1.0]])
    assert np.isnan(per_goal_share(reached, goal_y, slice(0, 1))[:, 0]).all()  # no (4, -2) episode yet


def test_the_goal_kernel_factor_is_sbrls_kernel_on_the_envs_standardisation():
    """The two goals differ by 4 in y; the env standardises y in [-8, 8] by √12/16 per unit, so
    with γ_k = 10 the factor is exp(-10 (4 √12/16)²) = exp(-7.5), not exp(-10 (4/16)²) = 0.54;
    by the goals' own range (y in [-2, 2]) exp(-10 · 12)."""
    from experiments.fig_5_7 import goal_bounds, goal_kernel_factor

    goals = [[4, 2], [4, -2]]
    assert np.allclose(goal_bounds(goals), ((-2, -8), (14, 8)))
    assert goal_kernel_factor(goals, 10.0) == pytest.approx(np.exp(-7.5), rel=1e-12)
    assert goal_kernel_factor(goals, 10.0, bounds="goals") == pytest.approx(np.exp(-120.0), rel=1e-9)
    assert goal_kernel_factor([[4, 2], [4, 2.0]], 10.0) == 1.0
