"""Practice: the first stage of Algorithm 3 (dissertation section 6.2.2, "RVM-Practice and
fRVM-RL").

    Collect L samples of tuple (s, a, s′) using environment dynamics.
    Set regression target z = s′ or the state changes z = s′ − s.
    Train RVM and discover basis RV_practice and weights w_practice.

No reward, goal or Q value enters practice. Here:

- **Samples** (:func:`collect`): ``random`` — L states drawn uniformly in a box (the text's
  "randomly generate samples p = (x_t, ẋ_t) in the range of …", §6.3.1), each with a
  uniformly random discrete action (the text gives no action for its random states; any
  fixed action would leave the others without bases), the env put into that state and
  stepped once. The state is set on the env directly (``env.state = s``), not through
  ``reset(options={"start_state": s})``: that checks s against the env's observation box,
  and the text's box for mountain car (ẋ ∈ [−2, 2]) lies outside the env's ±0.07 (the
  step then clips the velocity, as the dynamics do). ``dynamics`` — L consecutive steps of
  episodes with uniformly random actions from the env's own start distribution (the text's
  practice policy is not given; random actions are the "no-goal" behaviour of §6 and of
  the pretraining it follows, [96]), an episode restarted on termination or after
  ``episode_steps`` steps.
- **Targets** (:func:`targets`): z = s′ (``next``) or z = s′ − s (``change``), exactly as
  the env returns them (an angle that wraps gives its wrapped difference).
- **The RVM**: a state has D dimensions, an RVM one output; we fit **one RVM per state
  dimension** (:class:`sbrl.fa.RVM`, the batch fast RVM with its bias, each output with its
  own α, β and RVs — the "regular RVM" of §6.2.2, not chapter 3's online moRVM with its
  shared β), on inputs x = (s, a) (a the action's value, as every chapter-4 and -6 FA
  sees it), with the kernel of the fRVM that will use the basis: the RBF of width γ_k on
  inputs standardised by the env's state-action bounds (:mod:`sbrl.kernels`), so that the
  practised bases mean the same thing in fRVM-RL.
- **The basis** (:func:`union_basis`): the union of the D RVMs' relevance vectors, in
  output order, each input vector once (an RV that two outputs chose is one basis; the
  RVs are training inputs, so a repeat is an exact copy). Near-duplicates stay; the fRVM's
  own ``max_cosine`` guard switches off a column that nearly repeats an earlier one. The
  practice RVMs use the reference's alignment test (``max_cosine`` 1 − 1e-3), as every
  chapter config does, not the library's default (which refuses only exact copies).
- **The weights**: Algorithm 3 initialises the fRVM with w_practice, while the D RVMs give D
  weight vectors. We take the weights of their mean, Q_0(x) = (1/D) Σ_d f_d(x), which the
  union basis represents exactly: each basis's weight is the mean over the outputs of its
  weight there (0 where an output does not have it), the intercept the mean intercept
  (``initial_weights="practice"``); ``"zero"`` starts from w = 0 instead.

:func:`practise` returns the basis, the initial weights and per-output diagnostics
(:func:`diagnostics`: training RMSE, variances, log evidence; section 6.4.2's features).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from sklearn.exceptions import ConvergenceWarning

from sbrl.agents.common import StateActionInputs, as_state
from sbrl.fa import RVM
from sbrl.fa.sequential import REFERENCE_MAX_COSINE

__all__ = ["PracticeSamples", "PractisedBasis", "collect", "collect_random", "collect_dynamics", "targets",
           "union_basis", "diagnostics", "practise"]


@dataclass
class PracticeSamples:
    """L practice transitions (s, a, s′): states (L, D), action indices (L,), next states (L, D)."""

    states: np.ndarray
    actions: np.ndarray
    next_states: np.ndarray

    def __len__(self) -> int:
        return len(self.actions)


def _set_state(env, state: np.ndarray) -> None:
    """Put the (unwrapped) env into ``state`` (module docstring: why not reset's start_state)."""
    if not hasattr(env, "state"):
        raise TypeError(f"{type(env).__name__} has no settable state: random practice needs one")
    env.state = np.array(state, dtype=float)


def collect_random(env, n: int, low: Sequence[float], high: Sequence[float], rng: np.random.Generator,
                   env_seed: Optional[int] = None) -> PracticeSamples:
    """``n`` states uniform in the box [low, high) with a uniformly random action each; the
    env (unwrapped, with a settable ``state``) put into each state and stepped once. The
    states are drawn first (n × D), then the actions (n): the same numbers for the same rng."""
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    if low.shape != high.shape or np.any(low >= high):
        raise ValueError(f"the practice box needs low < high in every dimension (got {low}, {high})")
    n_actions = int(env.action_space.n)
    states = rng.uniform(low, high, size=(n, len(low)))
    actions = rng.integers(n_actions, size=n)
    env.reset(seed=env_seed)
    if as_state(env.state).shape != low.shape:
        raise ValueError(f"the practice box has {len(low)} dimensions, the env's state {len(as_state(env.state))}")
    next_states = np.empty_like(states)
    for i in range(n):
        _set_state(env, states[i])
        obs = env.step(int(actions[i]))[0]
        next_states[i] = as_state(obs)
    return PracticeSamples(states, actions.astype(int), next_states)


def collect_dynamics(env, n: int, rng: np.random.Generator, env_seed: Optional[int] = None,
                     episode_steps: Optional[int] = None) -> PracticeSamples:
    """``n`` consecutive transitions of episodes with uniformly random actions, from the
    env's own start distribution (first reset seeded by ``env_seed``); an episode restarts
    when it terminates or after ``episode_steps`` steps (None: never, but for termination)."""
    n_actions = int(env.action_space.n)
    s = as_state(env.reset(seed=env_seed)[0])
    states, next_states = np.empty((n, len(s))), np.empty((n, len(s)))
    actions = np.empty(n, dtype=int)
    t_episode = 0
    for i in range(n):
        a = int(rng.integers(n_actions))
        obs, _, terminated, _, _ = env.step(a)
        s2 = as_state(obs)
        states[i], actions[i], next_states[i] = s, a, s2
        t_episode += 1
        if terminated or (episode_steps is not None and t_episode >= episode_steps):
            s, t_episode = as_state(env.reset()[0]), 0
        else:
            s = s2
    return PracticeSamples(states, actions, next_states)


def collect(env, mode: str, n: int, rng: np.random.Generator, env_seed: Optional[int] = None,
            box: Optional[Tuple[Sequence[float], Sequence[float]]] = None,
            episode_steps: Optional[int] = None) -> PracticeSamples:
    """The practice samples of ``mode`` ``"random"`` (in ``box``, None: the env's
    ``state_bounds``) or ``"dynamics"`` (``episode_steps`` None: the env's registered
    episode limit, if it has one). ``env`` is the gymnasium env as made (wrapped or not)."""
    base = env.unwrapped
    if mode == "random":
        low, high = box if box is not None else base.state_bounds
        return collect_random(base, n, low, high, rng, env_seed)
    if mode == "dynamics":
        if episode_steps is None and env.spec is not None:
            episode_steps = env.spec.max_episode_steps
        return collect_dynamics(base, n, rng, env_seed, episode_steps)
    raise ValueError(f"practice mode must be 'random' or 'dynamics' (got {mode!r})")


def targets(samples: PracticeSamples, kind: str) -> np.ndarray:
    """(L, D) regression targets: z = s′ (``"next"``) or z = s′ − s (``"change"``)."""
    if kind == "next":
        return np.array(samples.next_states, dtype=float)
    if kind == "change":
        return np.asarray(samples.next_states, dtype=float) - np.asarray(samples.states, dtype=float)
    raise ValueError(f"practice target must be 'next' or 'change' (got {kind!r})")


def union_basis(relevance_vectors: Sequence[np.ndarray]) -> Tuple[np.ndarray, List[np.ndarray]]:
    """The de-duplicated union of several RV sets: (basis (k, d), and for each set the row of
    the basis each of its RVs became). Sets are taken in order and each input vector is kept
    at its first occurrence (matched exactly: RVs are copies of training inputs)."""
    sets = [np.asarray(rv, dtype=float) for rv in relevance_vectors]
    d = next((s.shape[1] for s in sets if s.ndim == 2), 0)
    rows: Dict[bytes, int] = {}
    basis: List[np.ndarray] = []
    where: List[np.ndarray] = []
    for s in sets:
        index = []
        for row in s.reshape(-1, d):
            key = np.ascontiguousarray(row).tobytes()
            if key not in rows:
                rows[key] = len(basis)
                basis.append(row.copy())
            index.append(rows[key])
        where.append(np.asarray(index, dtype=int))
    return np.array(basis, dtype=float).reshape(-1, d), where


def diagnostics(model: RVM, X: np.ndarray, z: np.ndarray) -> Dict[str, float]:
    """One practice RVM's diagnostics on its own training data (X, z):

    - ``rmse``: sqrt(mean((f(x_n) − z_n)²)), f the posterior mean (eq. 2.15);
    - ``target_var``: var(z), the spread the output had to explain;
    - ``noise_var``: 1/β, the RVM's estimate of the noise variance;
    - ``pred_var``: the mean over the training inputs of the predictive variance
      1/β + φ(x)ᵀΣφ(x) (eq. 2.16);
    - ``log_evidence``: the log marginal likelihood L = log N(z | 0, β⁻¹I + ΦA⁻¹Φᵀ) at the end
      of the fit (eq. 2.13; the "log likelihood" of section 6.4.2);
    - ``n_rv``, ``n_iter``, ``converged`` (0: stopped by its iteration cap)."""
    mean, std = model.predict(X, return_std=True)
    return {"rmse": float(np.sqrt(np.mean((mean - z) ** 2))), "target_var": float(np.var(z)),
            "noise_var": float(1.0 / model.beta_), "pred_var": float(np.mean(std**2)),
            "log_evidence": float(model.log_marginal_likelihood_), "n_rv": float(len(model.relevance_vectors_)),
            "n_iter": float(model.n_iter_), "converged": float(model.converged_)}


@dataclass
class PractisedBasis:
    """What practice hands to fRVM-RL.

    ``basis`` (k, d): the fixed basis inputs (the union of the outputs' RVs);
    ``weights`` (k,) and ``intercept``: the fRVM's initial weights w_0 (module docstring);
    ``models``: the D fitted RVMs; ``outputs``: each output's diagnostics
    (:func:`diagnostics`); ``samples``, ``inputs`` (L, d), ``targets`` (L, D)."""

    basis: np.ndarray
    weights: np.ndarray
    intercept: float
    models: List[RVM]
    outputs: List[Dict[str, float]]
    samples: PracticeSamples
    inputs: np.ndarray
    targets: np.ndarray
    where: List[np.ndarray] = field(default_factory=list)

    def metrics(self, prefix: str = "practice_") -> Dict[str, float]:
        """Flat metrics: ``practice_<name>_<d>`` per output d, and the basis counts
        ``practice_n_basis`` (k, after de-duplication) and ``practice_n_rv_sum`` (Σ_d)."""
        out: Dict[str, float] = {}
        for d, diag in enumerate(self.outputs):
            out.update({f"{prefix}{name}_{d}": value for name, value in diag.items()})
        out[f"{prefix}n_basis"] = float(len(self.basis))
        out[f"{prefix}n_rv_sum"] = float(sum(len(m.relevance_vectors_) for m in self.models))
        return out


def practise(env, inputs: StateActionInputs, mode: str, target: str, n_samples: int, gamma: float,
             rng: np.random.Generator, env_seed: Optional[int] = None, box=None, episode_steps: Optional[int] = None,
             max_iter: int = 100, tol: float = 1e-5, initial_weights: str = "practice",
             max_cosine: float = REFERENCE_MAX_COSINE) -> PractisedBasis:
    """Algorithm 3's practice: collect ``n_samples`` (L) samples (:func:`collect`), build the
    targets (:func:`targets`), fit one RVM per state dimension on x = (s, a) with the RBF
    of width ``gamma`` on the inputs standardised by ``inputs.bounds``, and return the
    union basis with the initial weights (module docstring) and the diagnostics. An RVM
    stopped by ``max_iter`` (the text's 100) is expected and recorded (``converged`` 0)."""
    if initial_weights not in ("practice", "zero"):
        raise ValueError(f"initial_weights must be 'practice' or 'zero' (got {initial_weights!r})")
    samples = collect(env, mode, int(n_samples), rng, env_seed, box, episode_steps)
    X = inputs.pairs(samples.states, samples.actions)
    Z = targets(samples, target)
    models, outputs = [], []
    for d in range(Z.shape[1]):
        model = RVM(gamma=float(gamma), bounds=inputs.bounds_list(), bias=True, max_iter=int(max_iter), tol=float(tol),
                    max_cosine=float(max_cosine))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            model.fit(X, Z[:, d])
        models.append(model)
        outputs.append(diagnostics(model, X, Z[:, d]))
    basis, where = union_basis([m.relevance_vectors_ for m in models])
    weights = np.zeros(len(basis))
    intercept = 0.0
    if initial_weights == "practice":
        for m, rows in zip(models, where):
            np.add.at(weights, rows, np.asarray(m.coef_, dtype=float))
        weights /= len(models)
        intercept = float(np.mean([m.intercept_ for m in models]))
    return PractisedBasis(basis, weights, intercept, models, outputs, samples, X, Z, where)
