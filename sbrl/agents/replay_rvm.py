"""RVM-RL with one function approximator and relevant experience replay (§5.2, Figure 5.1).

Chapter 5 reworks Algorithm 2 for continuous actions: "instead of maintaining multiple RVMs,
it shapes a single RVM with relevant experience replay" (Figure 5.1). One batch, top to bottom:

1. **collect** a batch of samples (s_t, a_t, r_t, s_{t+1}) with ε-greedy over the continuous
   action box, the greedy action from a pluggable :mod:`sbrl.action_search` component — RV
   sampling (eq. 5.2) for the RVM, gradient search (§5.1) for the network or the RVM;
2. **replay**: the snapshot memory's stored RV samples join the batch — "after each batch,
   [the modified RVM-RL] stores relevance vectors and replays them as a training sample that
   is combined with the new minibatch sample" (§5.2.1) — and every target is (re)computed,
   y = r + γ max_a Q(s', a) (y = r at a terminal s'), the max by the same action search;
3. **train** a fresh RVM on that set (chapter 5 is "the improved framework in Chapter 4
   without successive relevance vector transfer": the replayed samples are training samples,
   not initial bases — ``replay_as_initial_basis=True`` restores chapter 4's transfer);
4. **filter** it by its training RMSE (chapter 4's step 3, :mod:`sbrl.heuristics`);
5. if accepted, **update the weights** of the one RVM by Algorithm 2's rule
   w ← (1 − c) w + c w_new (the "additional weight update rule" of chapter 5's introduction)
   and **store** the new RVs' samples in the snapshot memory.

Choices where the text is silent (each a constructor argument):

- The weight update (``blend``). The one FA is a :class:`sbrl.fa.blended.BlendedRVM`; the
  blend is chapter 4's :class:`~sbrl.heuristics.UnionBlend` with ``discarded="zero"`` as the
  primary reading: the FA's bases become the new RVM's RVs, w = (1 − c) w_old + c w_new where
  the old FA had the basis too (a replayed RV the new fit kept), c · w_new where it is new, and
  an old basis the new fit dropped leaves ("The weights for discarded RVs become zero", §4.1).
  This keeps one RVM — its RV set is the latest fit's, "After training, 21 RVs are achieved"
  (§5.3) — whereas ``discarded="fade"`` (chapter 4's union) grows the basis set every batch.
- The snapshot memory (``transfer``). Primary: :class:`~sbrl.heuristics.LatestSnapshot`, the
  samples of the RVs of the one RVM (after an accepted fit, exactly the FA's bases): "stores
  relevance vectors and replays them" after each batch. :class:`~sbrl.heuristics.SnapshotStore`
  accumulates every accepted fit's RVs instead (chapter 4's "accumulated snapshot samples").
  Nothing is stored after a rejected fit, as in Algorithm 2.
- The batch (``batch``). ``"episode"`` (primary): one fit per episode — §5.3 counts episodes,
  "The episodes are repeated 200 times". An int N: one fit every N steps (a batch may span
  episodes; a partial batch waits for the next episode's steps).
- The Bellman max for gradient search starts each ascent at s_{t+1} from a_t, the action taken
  before s_{t+1} (the acting-time rule "start from the previous step's action").
- ε decays once per episode (§5.3: "exponentially decreasing ε value from 1 to 0.01" over the
  200 episodes), whatever the batch.

The network arm of Figure 5.5 (Lee & Anderson's search, ref. [57]) is the same loop with
``fa=MLPQNetwork(...)`` on [s, a] inputs, ``warm_start=True`` (trained in place), ``blend=Replace()``,
``transfer=NoTransfer()`` (a network has no RVs to replay), ``filter=AcceptAll()`` and
``search=GradientSearch(start="previous")``.

The env is stepped unwrapped (no gymnasium wrappers in the inner loop) and truncated at
``max_episode_steps`` (default: the registered limit, 1000 for the octopus arm).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Union

import gymnasium as gym
import numpy as np
from sklearn.base import clone
from sklearn.exceptions import ConvergenceWarning

from sbrl.action_search import ActionBox, ActionSearch, EpsilonGreedyActions, candidate_count
from sbrl.agents.common import Transitions, as_state, make_env
from sbrl.fa._base import resolve_kernel
from sbrl.fa.blended import BlendedRVM
from sbrl.heuristics import UnionBlend
from sbrl.policies import EpsilonGreedy

LogFn = Callable[[int, Dict[str, float]], None]


@dataclass
class ReplayRVMAgent:
    """One-FA RVM-RL with relevant experience replay (§5.2.1) over continuous actions.

    Parameters
    ----------
    env : gymnasium.Env or an env config (``id``, ``kwargs``, ``max_episode_steps``)
        A continuous-action env (``Box`` action space).
    fa : estimator template
        ``sbrl.fa.RVM`` (cloned for every fit) or ``MLPQNetwork`` (with ``warm_start``).
    search : ActionSearch
        The greedy action and the Bellman max (its ``box`` is bound to the env's if None).
    exploration : EpsilonGreedy
        The ε schedule (advanced once per episode).
    filter, blend, transfer : the heuristics of :mod:`sbrl.heuristics` (see the module docstring).
    rng : numpy Generator for exploration; ``env_seed`` seeds the env's first reset.
    gamma : float, default=0.99
        Discount. Chapter 5 does not give one; chapters 3 and 4 use 0.99.
    batch : "episode" or int, default="episode"
    replay_as_initial_basis : bool, default=False
        Also start the replayed samples in the model as initial bases (chapter 4's transfer).
    warm_start : bool, default=False
        Train ``fa`` itself on every batch (the network) instead of a clone.
    max_episode_steps : int or None
        Truncation; None takes the env's registered limit.
    """

    env: object
    fa: object
    search: ActionSearch
    exploration: EpsilonGreedy
    filter: object
    blend: object
    transfer: object
    rng: np.random.Generator
    env_seed: Optional[int] = None
    gamma: float = 0.99
    batch: Union[str, int] = "episode"
    replay_as_initial_basis: bool = False
    warm_start: bool = False
    max_episode_steps: Optional[int] = None
    episode: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        env = self.env if isinstance(self.env, gym.Env) else make_env(self.env)
        if self.max_episode_steps is None:
            spec = getattr(env, "spec", None)
            self.max_episode_steps = getattr(spec, "max_episode_steps", None)
        if not self.max_episode_steps or self.max_episode_steps < 1:
            raise ValueError("max_episode_steps is needed (the env has no registered limit)")
        self.env = env.unwrapped
        if not isinstance(self.env.action_space, gym.spaces.Box):
            raise ValueError(f"ReplayRVMAgent needs a Box action space (got {self.env.action_space})")
        if not (self.batch == "episode" or (isinstance(self.batch, (int, np.integer)) and self.batch >= 1)):
            raise ValueError(f"batch must be 'episode' or a positive number of steps (got {self.batch!r})")
        box = ActionBox.from_space(self.env.action_space)
        if self.search.box is None:
            self.search.box = box
        self.action_dim = box.dim
        self.state_dim = int(np.prod(self.env.observation_space.shape))
        self.policy = EpsilonGreedyActions(self.search, self.exploration)
        self.q = self._initial_q()
        self.last_model = None  # the last fitted model (accepted or not)
        self.last_replay: Optional[Transitions] = None  # the memory samples replayed in the last fit
        self._buffer: List[tuple] = []
        self._first_reset = True

    def _initial_q(self):
        """The one RVM starts empty, Q ≡ 0 ("empty features for RVM_0", Algorithm 2); with
        ``Replace`` (the network) there is no FA until the first fit."""
        if isinstance(self.blend, UnionBlend):
            return BlendedRVM(resolve_kernel(self.fa), self.state_dim + self.action_dim)
        return self.blend.initial_target(None, None)

    # ----- targets -----------------------------------------------------------------------
    def inputs(self, t: Transitions) -> np.ndarray:
        """x = [s, a] rows of a batch (the action columns last, §5.1.2)."""
        return np.hstack([np.asarray(t.states, dtype=float), np.asarray(t.actions, dtype=float)])

    def bellman_targets(self, t: Transitions) -> np.ndarray:
        """y = r + γ max_a Q(s', a), y = r at a terminal s' (Q-learning, Algorithm 2), with the
        current FA and the agent's action search for the max (each ascent from a_t)."""
        future = self.search.max_q(self.q, t.next_states, starts=t.actions)
        return t.rewards + self.gamma * np.where(t.terminals, 0.0, future)

    # ----- one batch: replay, targets, train, filter, update, store -----------------------------
    def train(self, batch: Transitions) -> Dict[str, float]:
        clock = time.perf_counter
        t0 = clock()
        replay = self.transfer.transitions()  # the snapshot memory (None when empty)
        pool = batch if replay is None else Transitions.concatenate([batch, replay])
        X, y = self.inputs(pool), self.bellman_targets(pool)  # replayed targets recomputed
        t1 = clock()
        model = self.fa if self.warm_start else clone(self.fa)
        # the chapter caps each RVM fit at 100 iterations: a capped fit is expected (recorded
        # as "converged"), not warned about
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            n = len(batch)
            if replay is not None and self.replay_as_initial_basis:
                model.fit(X[:n], y[:n], initial_basis=X[n:], initial_targets=y[n:])
            else:
                model.fit(X, y)
        t2 = clock()
        rmse = float(np.sqrt(np.mean((np.asarray(model.predict(X), dtype=float).ravel() - y) ** 2)))
        accepted = self.filter.accept(rmse, y)
        if accepted:
            self.q = self.blend.apply(self.q, model)  # w ← (1 − c) w + c w_new (or the network itself)
            if hasattr(model, "relevance_vectors_"):
                self.transfer.store(model.relevance_vectors_, X, pool)
        self.last_model, self.last_replay = model, replay
        metrics = {"train_rmse": rmse, "accepted": float(accepted), "replayed": float(0 if replay is None else len(replay)),
                   "time_targets": t1 - t0, "time_fit": t2 - t1, "target_mean": float(np.mean(y))}
        if hasattr(model, "relevance_vectors_"):
            metrics["new_rv"] = float(len(model.relevance_vectors_))
        if hasattr(model, "converged_"):
            metrics["converged"] = float(model.converged_)
        return metrics

    def _take_buffer(self) -> Transitions:
        S, A, R, S2, T = (np.array(col) for col in zip(*self._buffer))
        self._buffer = []
        return Transitions(S, A, R.astype(float), S2, T.astype(bool))

    # ----- one episode -------------------------------------------------------------------
    def run_episode(self) -> Dict[str, float]:
        """Act ε-greedily for one episode (to the goal or ``max_episode_steps``), fitting at the
        batch boundaries; returns the episode's metrics."""
        env, clock = self.env, time.perf_counter
        seed = self.env_seed if self._first_reset else None
        self._first_reset = False
        s = as_state(env.reset(seed=seed)[0])
        epsilon = self.policy.epsilon
        previous = None  # no action before the first step: GradientSearch starts at the centre
        total, steps, reached, t_select = 0.0, 0, False, 0.0
        fits = []
        for _ in range(int(self.max_episode_steps)):
            t0 = clock()
            a = np.asarray(self.policy.select(self.q, s, self.rng, start=previous), dtype=float)
            t_select += clock() - t0
            obs, r, terminated, truncated, _ = env.step(a)
            s2 = as_state(obs)
            self._buffer.append((s, a, float(r), s2, bool(terminated)))
            total += float(r)
            steps += 1
            if self.batch != "episode" and len(self._buffer) >= int(self.batch):
                fits.append(self.train(self._take_buffer()))
            s, previous = s2, a
            if terminated or truncated:
                reached = bool(terminated)
                break
        if self.batch == "episode":
            fits.append(self.train(self._take_buffer()))
        self.policy.advance()
        self.episode += 1
        return self._episode_metrics(steps, total, reached, epsilon, t_select, fits)

    def _episode_metrics(self, steps, total, reached, epsilon, t_select, fits) -> Dict[str, float]:
        m = {"steps": float(steps), "total_reward": total, "reached_goal": float(reached), "epsilon": epsilon,
             "time_action_selection_per_step": t_select / max(steps, 1), "n_fits": float(len(fits)),
             "accepted": float(sum(f["accepted"] for f in fits)),
             "time_fit": float(sum(f["time_fit"] for f in fits)),
             "time_targets": float(sum(f["time_targets"] for f in fits))}
        if fits:  # the episode's last fit
            m.update({k: fits[-1][k] for k in ("train_rmse", "replayed", "new_rv", "converged") if k in fits[-1]})
        if self.q is not None and hasattr(self.q, "relevance_vectors_"):
            m["n_rv"] = float(len(self.q.relevance_vectors_))
            m["n_rv_actions"] = float(candidate_count(self.q, self.action_dim))
        return m

    @property
    def model(self):
        """The FA the agent acts with (a BlendedRVM, the network, or None)."""
        return self.q

    def start_from(self, q: BlendedRVM, memory: Optional[Transitions]) -> None:
        """Start learning from transferred relevance vectors (fig-5.7): ``q`` becomes the one
        RVM and ``memory`` the snapshot memory replayed with the first batch — "we transfer the
        learned relevance vectors to tackle the changing goal problem" (§5.3). ``q``'s inputs
        must be this agent's [s, a] (the goal inside s)."""
        if not isinstance(self.blend, UnionBlend):
            raise ValueError("start_from needs the one-RVM agent (blend union); a network has no RVs to transfer")
        if q.n_features != self.state_dim + self.action_dim:
            raise ValueError(f"the transferred RVs have {q.n_features} inputs, this agent's [s, a] has "
                             f"{self.state_dim + self.action_dim}")
        self.q = q
        if hasattr(self.transfer, "memory"):
            self.transfer.memory = memory


def merge_transferred(agents: List[ReplayRVMAgent]):
    """The union of several trained agents' RVs and snapshot memories, the start of a transfer
    run (fig-5.7: "We train for two goals separately … After that, we transfer the learned
    relevance vectors", §5.3): every agent's bases with their learned weights (the goal inside
    the state tells the tasks apart, so no basis is shared), the mean of their biases, and
    their snapshot memories concatenated. Returns ``(BlendedRVM, Transitions or None)``."""
    models = [a.q for a in agents]
    if not models or not all(isinstance(m, BlendedRVM) for m in models):
        raise ValueError("merge_transferred needs one-RVM agents (each with a BlendedRVM)")
    q = BlendedRVM(models[0].kernel, models[0].n_features)
    q.set(np.vstack([m.relevance_vectors_ for m in models]), np.concatenate([m.coef_ for m in models]),
          float(np.mean([m.intercept_ for m in models])))
    memories = [a.transfer.transitions() for a in agents]
    memories = [m for m in memories if m is not None]
    return q, (Transitions.concatenate(memories) if memories else None)


def run_episodes(agent: ReplayRVMAgent, n_episodes: int, log: LogFn, progress=None) -> List[Dict[str, float]]:
    """The learning loop: ``n_episodes`` episodes, each logged as ``log(episode, metrics)``
    (episode 1 first); returns the metrics."""
    history = []
    for e in range(1, int(n_episodes) + 1):
        metrics = agent.run_episode()
        log(e, metrics)
        history.append(metrics)
        if progress is not None:
            progress.update(1)
    return history
