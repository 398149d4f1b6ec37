"""Online RVM-based SARSA: oRVM-RL / boRVM-RL / moRVM-RL (Algorithm 1, section 3.2).

The agent learns Q online, one observed sample at a time, with an online sparse Bayesian
function approximator (FA):

- **state-action layout** (oRVM-RL, boRVM-RL): one :class:`sbrl.fa.OnlineRVM` over the
  input x = (s, a), Q(s, a) = f(x) ~ N(μᵀφ(s, a), β⁻¹ + φᵀΣφ) (the predictive distribution
  of eqs. 2.15–2.16 as written at the top of section 3.2);
- **per-action layout** (moRVM-RL): one :class:`sbrl.fa.MultiOutputRVM` over the state s
  alone with one output per action, Q^(a)(s) = f^(a)(s) (eq. 3.1). A SARSA sample is a
  target for the action taken only, so only output a_t learns from it (``output=a_t``) and
  with its own β — section 3.2 explains why β_shared is a poor estimate under SARSA.

Algorithm 1, for every observed sample (s_t, a_t, r_t, s_{t+1}):

1. select a_{t+1} in s_{t+1} by the exploration heuristic (ε-greedy or softmax) on the
   current Q(s_{t+1}, ·);
2. the TD target ``y = r_t + γ Q(s_{t+1}, a_{t+1})`` (SARSA), or, as the text notes it can
   be implemented "by simply changing y", ``y = r_t + γ max_a Q(s_{t+1}, a)`` (Q-learning);
   a terminal s_{t+1} has value 0 (``y = r_t``);
3. refresh the stored targets of the RVs (and buffer candidates) with the current
   estimates, ``t_RV = Q(X_RV)`` — the old TD targets go stale as Q improves ("updating RV
   targets is critical for the learning performance"). Algorithm 1 names the RV targets;
   the buffer candidates' are refreshed too, since they go stale the same way and any of
   them may become an RV. Refreshing the RV targets alone gave the same picture in pilots
   (21- and 41-state chains optimal at the end, the marble diverging; fig-3.4 notes);
4. train the online RVM with the new sample (x_t, y): its incremental step, the fast
   marginal-likelihood updates, its decremental step (section 3.1).

Steps 3–4 are one call, ``fa.partial_fit(x, y, refresh_targets=True)``. The exploration
parameter decays once per **episode** (``exploration.advance()`` at the end of
:meth:`OnlineSARSAAgent.run_episode`): Algorithm 1 writes ε ← ε·c_ε inside the sample loop,
but the experiments of section 3.3 describe ε decaying "from 1 to 0.01" over the 500
episodes of a run, which is what the configs set (``steps`` = number of episodes).

**TD divergence.** Online TD with function approximation can diverge (the weights, and with
them Q and the refreshed targets, grow without bound). No policy's Q can exceed the largest
return, max|r| / (1 − γ); a target beyond :data:`DIVERGED_FACTOR` times that (or not finite)
is divergence beyond doubt, long before the RVM's evidence leaves double precision (its
targets reach 1e78 when it does). From that sample on the agent stops learning: the FA is
kept as it was, the run goes on acting with it for its remaining episodes (so its reward
curve has the length of every other run's), and ``diverged_at`` records the sample
(``run_episode``'s ``diverged`` is 1 from then on).

Episodes are stretches of a non-episodic task: every episode starts from a fresh reset
(the env's own start distribution) and runs ``n_steps`` steps; the last sample of an
episode still bootstraps on Q(s_{t+1}, a_{t+1}), because the time limit is not a terminal
state.
"""

from __future__ import annotations

import time
import warnings
from typing import Dict, Optional

import numpy as np
from sklearn.exceptions import ConvergenceWarning

from sbrl.agents.common import DIVERGED_FACTOR, StateActionInputs, as_state, diverges, make_env, state_bounds  # noqa: F401  (DIVERGED_FACTOR: re-exported)
from sbrl.fa._base import single_threaded_blas
from sbrl.fa.online import unconverged_fits

#: The TD-target rules: SARSA (Algorithm 1) and Q-learning (the one-line variant).
RULES = ("sarsa", "q_learning")
#: The input layouts of section 3.2.
LAYOUTS = ("state_action", "per_action")


def td_target(reward: float, q_next: np.ndarray, next_action: int, discount: float,
              rule: str = "sarsa", terminal: bool = False) -> float:
    """The oRVM-RL target of section 3.2.

    ``y = r + γ Q(s', a')`` (SARSA) or ``y = r + γ max_a Q(s', a)`` (Q-learning), where
    ``q_next`` holds Q(s', ·) for every action; ``y = r`` when s' is terminal.
    """
    if terminal:
        return float(reward)
    q_next = np.asarray(q_next, dtype=float)
    if rule == "sarsa":
        bootstrap = q_next[int(next_action)]
    elif rule == "q_learning":
        bootstrap = q_next.max()
    else:
        raise ValueError(f"rule must be one of {RULES} (got {rule!r})")
    return float(reward + discount * bootstrap)


def is_per_action(fa) -> bool:
    """True for a multi-output FA (moRVM): Q(s, ·) = f(s), one output per action."""
    return hasattr(fa, "estimators_") or "n_outputs" in getattr(fa, "get_params", lambda **_: {})(deep=False)


def count_bases(fa) -> int:
    """Number of kernel bases of an online FA: RVs of an (b)oRVM or of all moRVM outputs
    (0 before any data)."""
    try:
        return int(fa.n_relevance_vectors_)
    except Exception:  # NotFittedError / AttributeError: the empty model of Algorithm 1
        return 0


class OnlineSARSAAgent:
    """Algorithm 1 with any online FA exposing ``partial_fit``/``predict``.

    Parameters
    ----------
    env_cfg : the ``env`` config group (``sbrl.agents.common.make_env``).
    fa : an empty online FA: :class:`sbrl.fa.OnlineRVM` (state-action inputs; its
        ``bounds`` should be the state-action bounds, :meth:`input_bounds`) or
        :class:`sbrl.fa.MultiOutputRVM` with ``n_outputs`` = number of actions (state
        inputs). Its ``partial_fit`` must accept ``refresh_targets`` (and, multi-output,
        ``output``).
    exploration : :class:`sbrl.policies.EpsilonGreedy` or :class:`sbrl.policies.Softmax`.
    rng : the exploration generator; ``env_seed`` seeds the env's first reset (later resets
        continue its stream), so a seed fixes the whole run.
    discount : γ of the TD target (0.99 in section 3.3).
    rule : ``"sarsa"`` (Algorithm 1) or ``"q_learning"``.
    refresh_targets : step 3 of Algorithm 1 (``False`` only to study what it is worth).
    layout : ``"state_action"`` or ``"per_action"``; None infers it from the FA.
    """

    def __init__(self, env_cfg, fa, exploration, rng: np.random.Generator, env_seed: int,
                 discount: float = 0.99, rule: str = "sarsa", refresh_targets: bool = True,
                 layout: Optional[str] = None):
        if rule not in RULES:
            raise ValueError(f"rule must be one of {RULES} (got {rule!r})")
        if not 0 <= discount <= 1:
            raise ValueError(f"discount must be in [0, 1] (got {discount})")
        self.env_cfg = env_cfg
        self.env = make_env(env_cfg).unwrapped  # episodes are cut by n_steps, not a TimeLimit
        self.inputs = StateActionInputs(self.env)
        self.n_actions = self.inputs.n_actions
        # the inputs (s, a) of every action for one state, the action columns fixed (_q_state)
        self._x_buffer = self.inputs.all_actions(np.zeros(len(state_bounds(self.env)[0])))
        self.fa = fa
        self.layout = layout or ("per_action" if is_per_action(fa) else "state_action")
        if self.layout not in LAYOUTS:
            raise ValueError(f"layout must be one of {LAYOUTS} (got {self.layout!r})")
        if self.layout == "per_action":
            k = fa.get_params().get("n_outputs")
            if k is not None and int(k) != self.n_actions:
                raise ValueError(f"a per-action FA needs n_outputs = {self.n_actions} actions (got {k})")
        self.exploration = exploration
        self.rng = rng
        self.env_seed = env_seed
        self.discount = float(discount)
        self.rule = rule
        self.refresh_targets = bool(refresh_targets)
        self.episodes = 0
        self.samples = 0
        self.time_fit = 0.0
        self.time_env = 0.0
        self.max_abs_reward = 0.0  # max |r| seen: the return bound max|r| / (1 − γ)
        self.diverged_at: Optional[int] = None  # the sample at which TD diverged (module docstring)

    # -- inputs --------------------------------------------------------------------------
    @staticmethod
    def input_bounds(env, layout: str):
        """The FA's input normalisation: state-action bounds, or state bounds (moRVM)."""
        if layout == "per_action":
            low, high = state_bounds(env)
            return [low.tolist(), high.tolist()]
        return StateActionInputs(env).bounds_list()

    # -- the Q function ------------------------------------------------------------------
    def q_values(self, states: np.ndarray) -> np.ndarray:
        """(n, A) Q(s, ·) of the current FA (the prior mean 0 before any data)."""
        states = np.atleast_2d(np.asarray(states, dtype=float))
        if self.layout == "per_action":
            return np.asarray(self.fa.predict(states)).reshape(len(states), self.n_actions)
        return np.asarray(self.fa.predict(self.inputs.all_actions(states))).reshape(len(states), self.n_actions)

    def _q_state(self, state: np.ndarray) -> np.ndarray:
        """(A,) Q(s, ·) of one state: ``q_values(state)[0]``, the state-action inputs written
        into a buffer instead of built anew at every step."""
        if self.layout == "per_action":
            return self.q_values(state)[0]
        x = self._x_buffer
        x[:, : len(state)] = state
        return np.asarray(self.fa.predict(x), dtype=float)

    def _choose(self, q_state: np.ndarray) -> int:
        return self.exploration.choose(lambda: q_state, self.n_actions, self.rng)

    # -- one update of Algorithm 1 ------------------------------------------------------
    def update(self, state: np.ndarray, action: int, target: float) -> None:
        """Steps 3–4: refresh the RV targets, then train the FA on (x_t, y).

        The sample goes in as float64 arrays, the FA's own types, which its input checks
        pass through (a list would cost a scikit-learn ``check_array`` per step)."""
        if self.diverged_at is not None or self._diverges(target):
            return  # learning has stopped: TD diverged (module docstring)
        y = np.array([target], dtype=float)
        if self.layout == "per_action":
            self.fa.partial_fit(np.atleast_2d(state), y, output=int(action), refresh_targets=self.refresh_targets)
        else:
            self.fa.partial_fit(self.inputs.pairs(np.atleast_2d(state), [action]), y,
                                refresh_targets=self.refresh_targets)

    def _diverges(self, target: float) -> bool:
        """Whether ``target`` shows TD divergence: not finite, or beyond DIVERGED_FACTOR times
        the largest return max|r| / (1 − γ) (no bound for γ = 1 or before a reward ≠ 0);
        records the sample in ``diverged_at``."""
        if not diverges(float(target), self.max_abs_reward, self.discount):
            return False
        self.diverged_at = self.samples
        return True

    def run_episode(self, n_steps: int) -> Dict[str, float]:
        """One episode of Algorithm 1: ``n_steps`` samples from a fresh reset, each one a
        SARSA update; then the exploration parameter decays once. Returns the episode's
        ``reward`` (mean reward per step), ``return``, ``n_rv`` (bases of the FA at the
        end), ``exploration`` (ε or τ used during the episode), timings and
        ``unconverged_fits`` (the episode's per-sample fits that ``max_iter`` stopped: counted
        here, not warned about)."""
        env, clock = self.env, time.perf_counter
        seed = self.env_seed if self.episodes == 0 else None
        explore = self._exploration_value()
        s = as_state(env.reset(seed=seed)[0])
        a = self._choose(self._q_state(s))
        total = 0.0
        t_fit = t_env = 0.0
        stopped = unconverged_fits(self.fa)
        # The chapter caps each per-sample fit at 100 iterations: a fit the cap stops is
        # expected, and counted per episode ("unconverged_fits") instead of warned.
        with single_threaded_blas(), warnings.catch_warnings():  # entered once per episode, not per step
            warnings.simplefilter("ignore", ConvergenceWarning)
            for _ in range(n_steps):
                t0 = clock()
                obs, r, terminated, _, _ = env.step(a)
                t1 = clock()
                s2 = as_state(obs)
                self.max_abs_reward = max(self.max_abs_reward, abs(float(r)))
                if terminated:  # none of chapter 3's tasks ends; kept for completeness
                    self.update(s, a, td_target(r, None, None, self.discount, self.rule, terminal=True))
                    s = as_state(env.reset()[0])
                    a = self._choose(self._q_state(s))
                else:
                    q_next = self._q_state(s2)                  # Q(s_{t+1}, ·), before the update
                    a2 = self._choose(q_next)                   # step 1: a_{t+1}
                    y = td_target(r, q_next, a2, self.discount, self.rule)  # step 2
                    self.update(s, a, y)                        # steps 3-4
                    s, a = s2, a2  # a_{t+1} is the action taken next (on-policy)
                t_env += t1 - t0
                t_fit += clock() - t1
                total += r
                self.samples += 1
        self.exploration.advance()
        self.episodes += 1
        self.time_fit += t_fit
        self.time_env += t_env
        return {"reward": total / n_steps, "return": total, "n_rv": float(count_bases(self.fa)),
                "exploration": explore, "time_fit": t_fit, "time_env": t_env,
                "diverged": float(self.diverged_at is not None),
                "unconverged_fits": float(unconverged_fits(self.fa) - stopped)}

    def _exploration_value(self) -> float:
        for name in ("epsilon", "temperature"):
            if hasattr(self.exploration, name):
                return float(getattr(self.exploration, name))
        return float("nan")

    # -- what the agent learned ----------------------------------------------------------
    def greedy_actions(self, states: np.ndarray) -> np.ndarray:
        """argmax_a Q(s, a) for each state (ties: the first action)."""
        return self.q_values(states).argmax(axis=1)

    @property
    def model(self):
        """The FA: what the agent acts with (``sbrl.fa.load_npz`` reloads its snapshot)."""
        return self.fa
