"""Continuous-action selection over a Q function of x = [s, a] (chapter 5).

The greedy action maximises the estimate over a box of real-valued actions,

    a*_t = argmax_a Q(s_t, a),        a ∈ [low, high]  (the octopus arm: [0, 1]^30),

and chapter 5 gives two ways to approximate the argmax:

- :class:`RVSampling` — **RV sampling** (§5.2.2, eq. 5.2): the candidates are the distinct
  actions stored in the relevance vectors X^(RVM) = [s^(RVM), a^(RVM)]; one vectorised
  prediction scores them all at s_t. Cost: one Q evaluation per distinct RV action.
- :class:`GradientSearch` — **gradient action search** (§5.1): ascend Q(s_t, ·) by Møller's
  SCG (:func:`sbrl.optim.scg.scg`) with the input gradient of the FA — for the RVM eq. 5.1,
  ∂Q/∂a = −2γ (w ⊙ φ)ᵀ (a − a'), taken from the kernel object (its normalisation and, for
  the product kernel of §5.2.3, the product rule: :meth:`sbrl.kernels.Kernel.gradient`); for
  the neural network back-propagation to the action inputs, ∂Q/∂a = wᵀ ⊙ (1 − z²) v^(a)ᵀ
  (§5.1.1, :meth:`sbrl.fa.nn.MLPQNetwork.input_gradient`).
- :class:`RVStartedGradientSearch` — both: gradient search from every RV action, the best
  end point kept: the chapter's future work, "we can combine Equation (5.1) and Equation
  (5.2) by using the RV actions as starting position for gradient search for improved
  learning performance in early stage" (§5.4).

Every search has one interface::

    search.search(q_fa, state, rng, start=None) -> (action, q)   # a*, Q(s, a*)
    search.select(q_fa, state, rng, start=None) -> action
    search.max_q(q_fa, states, starts=None) -> (n,) max_a Q(s_i, a)  # Bellman targets

The gradient searches run compiled where the FA has a compiled Q(s_t, ·) — the one RVM or a
fitted RVM with an RBF or state × action product kernel, the network
(:mod:`sbrl.action_objectives`: numba, some 30× faster than numpy per action) — one state at a
time, so :meth:`~GradientSearch.max_q` is the acting search's per state exactly. For any other
FA (or ``compiled=False``) they run numpy, and :meth:`~GradientSearch.max_q` is one lockstep
SCG over all n ascents (:func:`sbrl.optim.scg.scg_batch`: one FA call over the (n, d) rows per
SCG phase, and the FA's row-vectorised gradient, ``input_gradient``, where it has one); per
state the result is the one-state search's, to rounding (:meth:`GradientSearch.search_batch`).

``q_fa`` is any FA over [s, a] rows with ``predict`` — a fitted :class:`sbrl.fa.RVM`, the
chapter's one RVM :class:`sbrl.fa.blended.BlendedRVM`, an :class:`~sbrl.fa.nn.MLPQNetwork` —
or None (nothing learned yet: Q ≡ 0). The action columns are the last dim(a) inputs ("Since
x = [sᵀ aᵀ], the last dim(a) columns are gradient for action search", §5.1.2).

The empty model. "In the beginning, since the RVM-RL agent starts learning with no RV basis,
the agent explores the world randomly" (§5.3): with no FA, or an RVM without kernel bases (so
that Q does not depend on a), :meth:`search` returns a uniform random action from the box (the
box centre when no ``rng`` is given), and :meth:`max_q` the constant Q.

:class:`EpsilonGreedyActions` wraps a search into the ε-greedy policy: with probability ε a
uniform random action in the box, otherwise the search's action.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import NamedTuple, Optional

import numpy as np

from sbrl.action_objectives import ascend_compiled, compiled_objective, factorised_scores, q_values
from sbrl.fa.blended import expansion_gradient
from sbrl.optim.scg import scg_batch
from sbrl.kernels import Kernel
from sbrl.policies import EpsilonGreedy

__all__ = ["ActionBox", "SearchResult", "ActionSearch", "RVSampling", "GradientSearch",
           "RVStartedGradientSearch", "EpsilonGreedyActions", "rv_actions", "candidate_count",
           "q_predict", "q_action_gradient", "q_action_gradient_rows"]


@dataclass(frozen=True)
class ActionBox:
    """The box [low, high] of real-valued actions (a gymnasium ``Box`` action space)."""

    low: np.ndarray
    high: np.ndarray

    def __post_init__(self) -> None:
        low, high = np.asarray(self.low, dtype=float).ravel(), np.asarray(self.high, dtype=float).ravel()
        if low.shape != high.shape or not np.all(np.isfinite(low) & np.isfinite(high)) or np.any(high <= low):
            raise ValueError(f"an action box needs finite low < high of one shape (got {self.low!r}, {self.high!r})")
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)

    @classmethod
    def from_space(cls, space) -> "ActionBox":
        return cls(space.low, space.high)

    @property
    def dim(self) -> int:
        return len(self.low)

    @property
    def centre(self) -> np.ndarray:
        return (self.low + self.high) / 2.0

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """A uniform random action (one ``rng.uniform`` call of dim(a) draws)."""
        return rng.uniform(self.low, self.high)

    def contains(self, a) -> bool:
        a = np.asarray(a, dtype=float)
        return bool(np.all(a >= self.low) and np.all(a <= self.high))


class SearchResult(NamedTuple):
    action: np.ndarray
    q: float


# ----- what a search reads from an FA ------------------------------------------------------------
def q_predict(q_fa, X: np.ndarray) -> np.ndarray:
    """Q at each row of X ((n,)); 0 without an FA."""
    if q_fa is None:
        return np.zeros(len(X))
    return np.asarray(q_fa.predict(X), dtype=float).ravel()


def q_action_gradient(q_fa, X: np.ndarray, action_dim: int) -> np.ndarray:
    """∂Q/∂a at each row of X, (n, dim(a)): the last dim(a) columns of the input gradient —
    eq. 5.1 for an RVM (``predict_gradient``), back-propagation (§5.1.1) for the network
    (``input_gradient``)."""
    if q_fa is None:
        return np.zeros((len(X), action_dim))
    if hasattr(q_fa, "predict_gradient"):
        G = q_fa.predict_gradient(X)
    elif hasattr(q_fa, "input_gradient"):
        G = q_fa.input_gradient(X)
    else:
        raise TypeError(f"{type(q_fa).__name__} gives no input gradient (predict_gradient or input_gradient)")
    return np.asarray(G, dtype=float).reshape(len(X), -1)[:, -action_dim:]


def q_action_gradient_rows(q_fa, X: np.ndarray, action_dim: int) -> np.ndarray:
    """:func:`q_action_gradient` by the FA's row-vectorised input gradient: ``input_gradient``
    (the network; :meth:`sbrl.fa.blended.BlendedRVM.input_gradient`), or for a fitted RVM
    :func:`sbrl.fa.blended.expansion_gradient` of its bases; equal to rounding."""
    if q_fa is not None and not hasattr(q_fa, "input_gradient") and hasattr(q_fa, "kernel_") \
            and len(getattr(q_fa, "relevance_vectors_", ())) and isinstance(q_fa.kernel_, Kernel):
        return expansion_gradient(q_fa.kernel_, X, q_fa.relevance_vectors_, q_fa.coef_)[:, -action_dim:]
    if q_fa is not None and hasattr(q_fa, "input_gradient"):
        return np.asarray(q_fa.input_gradient(X), dtype=float).reshape(len(X), -1)[:, -action_dim:]
    return q_action_gradient(q_fa, X, action_dim)


def rv_actions(q_fa, action_dim: int) -> np.ndarray:
    """ã^(RVM): the action columns of the relevance vectors, duplicates removed, in the order
    of their first occurrence (eq. 5.2: "the candidate actions are ã^(RVM) after removing
    duplicate elements"); (0, dim(a)) for no FA or no bases. Duplicates are exact: the same
    stored action taken in different states."""
    rv = getattr(q_fa, "relevance_vectors_", None) if q_fa is not None else None
    if rv is None or len(rv) == 0:
        return np.zeros((0, action_dim))
    A = np.asarray(rv, dtype=float)[:, -action_dim:]
    _, first = np.unique(A, axis=0, return_index=True)
    return A[np.sort(first)]


def _has_bases(q_fa) -> bool:
    """Whether Q can depend on the action: a network always, an RVM when it has kernel bases."""
    if q_fa is None:
        return False
    rv = getattr(q_fa, "relevance_vectors_", None)
    return rv is None or len(rv) > 0  # no relevance_vectors_ attribute: not a kernel model (the NN)


def _rows(state: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """[s, a] rows: the one state beside each action."""
    X = np.empty((len(actions), len(state) + actions.shape[1]))
    X[:, : len(state)] = state
    X[:, len(state):] = actions
    return X


def _pair_rows(states: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """[s_i, a_i] rows."""
    return np.hstack([states, actions])


#: rows per FA call when scoring every (state, RV action) pair
_SCORE_ROWS = 20000


def _scores(q_fa, states: np.ndarray, A: np.ndarray) -> np.ndarray:
    """Q(s_i, a_j) for every state and action, (n, m): predicts over the state-major pairs,
    in chunks of about ``_SCORE_ROWS`` rows."""
    n, m = len(states), len(A)
    out = np.empty((n, m))
    step = max(1, _SCORE_ROWS // max(m, 1))
    for i in range(0, n, step):
        S = states[i:i + step]
        X = np.hstack([np.repeat(S, m, axis=0), np.tile(A, (len(S), 1))])
        out[i:i + step] = q_predict(q_fa, X).reshape(len(S), m)
    return out


def _states_starts(states, starts, box: ActionBox):
    """states as (n, dim(s)); starts as (n, dim(a)) or None."""
    states = np.atleast_2d(np.asarray(states, dtype=float))
    if starts is not None:
        starts = np.asarray(starts, dtype=float).reshape(len(states), box.dim)
    return states, starts


# ----- the searches --------------------------------------------------------------------------------
class ActionSearch(ABC):
    """A continuous-action argmax over Q(s, ·) on an :class:`ActionBox`.

    ``box`` may be left None at construction: the agent binds it to its env's action space."""

    def __init__(self, box: Optional[ActionBox] = None):
        self.box = box

    def _box(self) -> ActionBox:
        if self.box is None:
            raise ValueError(f"{type(self).__name__} has no action box (set .box, or let the agent bind it)")
        return self.box

    def search(self, q_fa, state, rng: Optional[np.random.Generator] = None, start=None) -> SearchResult:
        state = np.asarray(state, dtype=float).ravel()
        box = self._box()
        if not _has_bases(q_fa):  # nothing learned: Q(s, ·) is constant (§5.3's random start)
            a = box.sample(rng) if rng is not None else box.centre
            return SearchResult(a, float(q_predict(q_fa, _rows(state, a[None]))[0]))
        return self._search(q_fa, state, None if start is None else np.asarray(start, dtype=float).ravel())

    def select(self, q_fa, state, rng: Optional[np.random.Generator] = None, start=None) -> np.ndarray:
        """a*_t for state s_t (``start``: the previous step's action, for the searches that use it)."""
        return self.search(q_fa, state, rng, start).action

    def max_q(self, q_fa, states, starts=None) -> np.ndarray:
        """max_a Q(s_i, a) per row of ``states`` as this search finds it (the Q-learning target
        y = r + γ max_a Q(s', a) uses the same search as acting); ``starts`` (n, dim(a)): each
        search's start where it takes one. Per state by default; RV sampling is vectorised."""
        states = np.atleast_2d(np.asarray(states, dtype=float))
        out = np.empty(len(states))
        for i, s in enumerate(states):
            out[i] = self.search(q_fa, s, None, None if starts is None else starts[i]).q
        return out

    @abstractmethod
    def _search(self, q_fa, state: np.ndarray, start: Optional[np.ndarray]) -> SearchResult:
        """The search itself, for a model with at least one kernel basis (``search`` handles
        the empty model)."""


class RVSampling(ActionSearch):
    """RV sampling (§5.2.2, eq. 5.2): a*_t = argmax over ã^(RVM) of Q_w(s_t, a).

    The candidates are the distinct action parts of the FA's relevance vectors
    (:func:`rv_actions`, cached while the FA's ``relevance_vectors_`` array is the same object);
    all are scored by one ``predict`` call. Ties go to the first candidate (first RV). Needs an
    FA with ``relevance_vectors_`` (an RVM); an FA without bases gives a random action.

    ``factorised=True`` scores them by the kernel's split at the action columns instead
    (:func:`sbrl.action_objectives.factorised_scores`: the state-kernel row once, the
    candidates' action kernel once per model), where the kernel splits (the RBF on [s, a], a
    state × action product kernel): the same scores to rounding, at a cost that hardly grows
    with the number of candidates. The default (False) is the arithmetic of the committed
    chapter-5 runs (the rounding differs, and an RL run is chaotic in it).
    """

    def __init__(self, box: Optional[ActionBox] = None, factorised: bool = False):
        super().__init__(box)
        self.factorised = bool(factorised)
        self._cache = (None, None)  # (relevance_vectors_ array, its candidate actions)

    def _score(self, q_fa, states: np.ndarray, A: np.ndarray) -> np.ndarray:
        """Q(s_i, a_j), (n, m): factorised where asked for and possible, else by ``predict``."""
        scores = factorised_scores(q_fa, states, A) if self.factorised else None
        return _scores(q_fa, states, A) if scores is None else scores

    def candidates(self, q_fa) -> np.ndarray:
        rv = getattr(q_fa, "relevance_vectors_", None)
        if rv is None:
            raise TypeError(f"RV sampling needs an FA with relevance vectors (got {type(q_fa).__name__})")
        if self._cache[0] is not rv:
            self._cache = (rv, rv_actions(q_fa, self._box().dim))
        return self._cache[1]

    def _search(self, q_fa, state, start) -> SearchResult:
        A = self.candidates(q_fa)
        q = self._score(q_fa, state[None], A)[0] if self.factorised else q_predict(q_fa, _rows(state, A))
        best = int(np.argmax(q))
        return SearchResult(A[best].copy(), float(q[best]))

    def max_q(self, q_fa, states, starts=None) -> np.ndarray:
        """max over ã^(RVM) of Q(s_i, a) for every state at once: one predict over the
        (n · m) pairs, state-major."""
        states = np.atleast_2d(np.asarray(states, dtype=float))
        if not _has_bases(q_fa):  # Q does not depend on a: evaluate it at the box centre
            centre = np.tile(self._box().centre, (len(states), 1))
            return q_predict(q_fa, np.hstack([states, centre]))
        A = self.candidates(q_fa)
        if self.factorised:
            return self._score(q_fa, states, A).max(axis=1)
        n, m = len(states), len(A)
        X = np.hstack([np.repeat(states, m, axis=0), np.tile(A, (n, 1))])
        return q_predict(q_fa, X).reshape(n, m).max(axis=1)

    def best_batch(self, q_fa, states: np.ndarray) -> np.ndarray:
        """RV sampling's action for every row of ``states`` ((n, dim(a))): the per-state
        argmax (first on ties) over the (n, m) scores."""
        A = self.candidates(q_fa)
        return A[np.argmax(self._score(q_fa, states, A), axis=1)]


class GradientSearch(ActionSearch):
    """Gradient action search (§5.1): maximise Q(s_t, a) over the box by SCG.

    Parameters
    ----------
    box : ActionBox or None
    max_iter : int, default=20
        SCG iterations per search. The text gives none for the search; 20 is the iteration
        limit chapter 4 uses for SCG training of the networks.
    start : {"best_rv", "previous"}, default="best_rv"
        Where the ascent starts — "the current greedy action": ``"best_rv"``, RV sampling's
        choice (eq. 5.2) when the FA has relevance vectors, else the given ``start``;
        ``"previous"``, the given ``start`` (the agent passes the previous step's action, as in
        Lee & Anderson's search, ref. [57]). Without either: the centre of the box.
    compiled : bool, default=True
        Run each search by the compiled SCG on the compiled Q(s_t, ·) of
        :mod:`sbrl.action_objectives` where the FA has one (the one RVM or a fitted RVM with
        an RBF or state × action product kernel, the network); False, or any other FA: numpy
        (:func:`sbrl.optim.scg.scg_batch` on the FA's ``predict`` and input gradient). The two
        agree to rounding; the compiled one is some 50× faster per action.

    The box. SCG is unconstrained, so it optimises u ∈ ℝ^dim(a) with the bounded
    reparameterisation a(u) = low + (high − low) · (1 + sin u)/2, which lies in the box for
    every u (and reaches its faces, the "full contraction" 1 and "release" 0 of Figure 5.6, at
    u = ±π/2 with zero slope, so a face is a smooth optimum rather than a kink). The chain rule
    gives ∂Q/∂u = ∂Q/∂a ⊙ (high − low) cos(u)/2. A start on a face (where the slope vanishes)
    is moved inwards by 1e-6 of the width. SCG accepts only steps that do not lower Q, and the
    result is the better of the end point and the start, so the search never returns a lower
    Q than its start.
    """

    #: how far a start on a face of the box is moved inwards (fraction of the width)
    FACE_MARGIN = 1e-6

    def __init__(self, box: Optional[ActionBox] = None, max_iter: int = 20, start: str = "best_rv",
                 compiled: bool = True):
        super().__init__(box)
        if start not in ("best_rv", "previous"):
            raise ValueError(f"start must be 'best_rv' or 'previous' (got {start!r})")
        if int(max_iter) != max_iter or max_iter < 0:
            raise ValueError(f"max_iter must be a non-negative integer (got {max_iter!r})")
        self.max_iter = int(max_iter)
        self.start = start
        self.compiled = bool(compiled)
        self._rv = RVSampling()

    def _start(self, q_fa, state, start) -> np.ndarray:
        if self.start == "best_rv" and getattr(q_fa, "relevance_vectors_", None) is not None:
            self._rv.box = self.box
            return self._rv._search(q_fa, state, None).action
        return self._box().centre if start is None else start

    def _search(self, q_fa, state, start) -> SearchResult:
        return self.ascend(q_fa, state, self._start(q_fa, state, start))

    def ascend(self, q_fa, state: np.ndarray, a0: np.ndarray) -> SearchResult:
        """SCG ascent of Q(s, a(u)) from a0 (see the class docstring for a(u))."""
        state = np.asarray(state, dtype=float).ravel()
        A, q = self.ascend_starts(q_fa, state, np.asarray(a0, dtype=float).reshape(1, -1), self._objective(q_fa, state))
        return SearchResult(A[0], float(q[0]))

    def ascend_starts(self, q_fa, state: np.ndarray, A0: np.ndarray, objective=None) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`ascend` from every row of A0 (k, dim(a)) at the one state: ``(A, q)``, each
        the better of its end point and its start — by the compiled SCG on ``objective``
        (:func:`sbrl.action_objectives.ascend_compiled`), or without one by numpy, one ascent
        at a time."""
        if objective is not None:
            return ascend_compiled(objective, A0, self.max_iter, self.FACE_MARGIN)
        ends = [self._ascend(q_fa, state[None], a0[None], q_action_gradient) for a0 in A0]
        return np.vstack([A for A, _ in ends]), np.concatenate([q for _, q in ends])

    def _objective(self, q_fa, state):
        """The compiled objective at ``state`` (:mod:`sbrl.action_objectives`), or None: not
        ``compiled``, or an FA / kernel without one (the numpy path)."""
        return compiled_objective(q_fa, state, self._box()) if self.compiled else None

    def _u_of(self, A0: np.ndarray) -> np.ndarray:
        """u with a(u) = A0 (a start on a face moved inwards by FACE_MARGIN of the width)."""
        box = self._box()
        Z0 = 2.0 * (A0 - box.low) / (box.high - box.low) - 1.0
        return np.arcsin(np.clip(Z0, -1.0 + 2 * self.FACE_MARGIN, 1.0 - 2 * self.FACE_MARGIN))

    def _action_of(self, U: np.ndarray) -> np.ndarray:
        """a(u) = low + (high − low)(1 + sin u)/2, clipped to the box against rounding."""
        box = self._box()
        return np.clip(box.low + (box.high - box.low) * (1.0 + np.sin(U)) / 2.0, box.low, box.high)

    def search_batch(self, q_fa, states, starts=None) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`search` for every row of ``states`` at once — ``(actions (n, dim(a)),
        q (n,))`` (``starts``: (n, dim(a)), each search's given start). Compiled, per state:
        :meth:`search`'s result without ``rng`` exactly; numpy, one lockstep SCG: the same to
        rounding (the FA is evaluated over many rows at a time, with its row-vectorised
        gradient, :func:`q_action_gradient_rows`)."""
        box = self._box()
        states, starts = _states_starts(states, starts, box)
        if not _has_bases(q_fa):  # Q(s, ·) constant: the box centre, as search() without rng
            A = np.tile(box.centre, (len(states), 1))
            return A, q_predict(q_fa, _pair_rows(states, A))
        return self.ascend_batch(q_fa, states, self._starts_batch(q_fa, states, starts))

    def max_q(self, q_fa, states, starts=None) -> np.ndarray:
        """max_a Q(s_i, a) per row of ``states`` by :meth:`search_batch` (one lockstep SCG)."""
        return self.search_batch(q_fa, states, starts)[1]

    def _starts_batch(self, q_fa, states, starts) -> np.ndarray:
        """:meth:`_start` for every state."""
        if self.start == "best_rv" and getattr(q_fa, "relevance_vectors_", None) is not None:
            self._rv.box = self.box
            return self._rv.best_batch(q_fa, states)
        return np.tile(self._box().centre, (len(states), 1)) if starts is None else starts

    #: ascents per lockstep SCG run in :meth:`ascend_batch` (bounds the working memory)
    BATCH = 8192

    def ascend_batch(self, q_fa, states: np.ndarray, A0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`ascend` from A0[i] at states[i] for every row: ``(A, q)``. Per state by the
        compiled SCG where the FA has a compiled objective, else one lockstep numpy SCG."""
        A, q = self.ascend_grouped(q_fa, states, A0[:, None, :])
        return A[:, 0], q[:, 0]

    def ascend_grouped(self, q_fa, states: np.ndarray, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`ascend` from each S[i, j] (n, k, dim(a)) at states[i]: ``(A (n, k, dim(a)),
        q (n, k))``; compiled, one state's k ascents per call (its objective built once), or
        all n·k in one lockstep numpy SCG."""
        n, k, da = S.shape
        objective = self._objective(q_fa, states[0]) if n else None
        if objective is not None:
            A, q = np.empty(S.shape), np.empty((n, k))
            for i in range(n):
                state_objective = objective if i == 0 else self._objective(q_fa, states[i])
                A[i], q[i] = self.ascend_starts(q_fa, states[i], S[i], state_objective)
            return A, q
        states, A0 = np.repeat(states, k, axis=0), S.reshape(n * k, da)
        A, q = np.empty(A0.shape), np.empty(len(A0))
        for i in range(0, len(A0), self.BATCH):
            rows = slice(i, i + self.BATCH)
            A[rows], q[rows] = self._ascend(q_fa, states[rows], A0[rows], q_action_gradient_rows)
        return A.reshape(n, k, da), q.reshape(n, k)

    def _ascend(self, q_fa, states: np.ndarray, A0: np.ndarray, gradient) -> tuple[np.ndarray, np.ndarray]:
        """SCG ascents of Q(s_i, a(u)) from A0[i], one per row, by one :func:`scg_batch`;
        ``gradient(q_fa, X, dim(a))``: ∂Q/∂a at the rows X. Each ascent's result is the
        better of its end point and its start."""
        box = self._box()
        width = box.high - box.low
        ds, da = states.shape[1], box.dim
        A0 = np.clip(A0, box.low, box.high)

        def rows(U, idx):  # [s_i, a(u_i)] for the problems idx
            X = np.empty((len(idx), ds + da))
            X[:, :ds] = states[idx]
            X[:, ds:] = self._action_of(U)
            return X

        def neg_q(U, idx):  # SCG minimises
            return -q_predict(q_fa, rows(U, idx))

        def neg_grad(U, idx):  # chain rule through a(u)
            return -gradient(q_fa, rows(U, idx), da) * width * np.cos(U) / 2.0

        res = scg_batch(neg_q, neg_grad, self._u_of(A0), max_iter=self.max_iter)
        A_end, q_end = self._action_of(res.x), -res.f
        q0 = q_predict(q_fa, _pair_rows(states, A0))
        start = q0 >= q_end
        return np.where(start[:, None], A0, A_end), np.where(start, q0, q_end)


class RVStartedGradientSearch(GradientSearch):
    """Gradient search from every RV action (ã^(RVM), eq. 5.2's candidates), best end kept.

    Each ascent ends no lower than its start, so the result is at least RV sampling's Q.
    ``max_starts``: only that many best-scoring RV actions start an ascent (None: all);
    the given ``start`` (previous action), if any, is one more start. Without RVs it is
    :class:`GradientSearch` from the given start (or the box centre).
    """

    def __init__(self, box: Optional[ActionBox] = None, max_iter: int = 20, max_starts: Optional[int] = None,
                 compiled: bool = True):
        super().__init__(box, max_iter=max_iter, start="previous", compiled=compiled)
        if max_starts is not None and (int(max_starts) != max_starts or max_starts < 1):
            raise ValueError(f"max_starts must be a positive integer or None (got {max_starts!r})")
        self.max_starts = None if max_starts is None else int(max_starts)

    def _starts(self, q_fa, state, start, objective) -> np.ndarray:
        """The starts at one state (k, dim(a)): the (best ``max_starts``) RV actions, ranked
        by Q(state, ·) — the compiled objective's where there is one, else ``predict`` — then
        the given start; the box centre if there is neither."""
        starts = np.zeros((0, self._box().dim))
        if getattr(q_fa, "relevance_vectors_", None) is not None:
            self._rv.box = self.box
            starts = self._rv.candidates(q_fa)
            if self.max_starts is not None and len(starts) > self.max_starts:
                q = q_values(objective, starts) if objective is not None else q_predict(q_fa, _rows(state, starts))
                starts = starts[np.argsort(-q, kind="stable")[: self.max_starts]]
        if start is not None:
            starts = np.vstack([starts, start[None]])
        return self._box().centre[None] if len(starts) == 0 else starts

    def _search(self, q_fa, state, start, objective=None) -> SearchResult:
        """The best of the ascents from :meth:`_starts` (``objective``: the state's compiled
        objective if the caller has it already)."""
        objective = self._objective(q_fa, state) if objective is None else objective
        A, q = self.ascend_starts(q_fa, state, self._starts(q_fa, state, start, objective), objective)
        best = int(np.argmax(q))  # the first on ties
        return SearchResult(A[best], float(q[best]))

    def search_batch(self, q_fa, states, starts=None) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`search` for every state at once, the best of each state's k ascents (the
        first on ties, as :meth:`_search` keeps it): per state by the compiled search where
        the FA has a compiled objective, else all k ascents of all n states (the same starts
        as :meth:`_search` picks) in one lockstep numpy SCG."""
        box = self._box()
        states, starts = _states_starts(states, starts, box)
        n = len(states)
        if not _has_bases(q_fa):
            A = np.tile(box.centre, (n, 1))
            return A, q_predict(q_fa, _pair_rows(states, A))
        first = self._objective(q_fa, states[0])
        if first is not None:  # compiled: the per-state search
            results = [self._search(q_fa, s, None if starts is None else starts[i], first if i == 0 else None)
                       for i, s in enumerate(states)]
            return np.array([r.action for r in results]), np.array([r.q for r in results])
        S = np.zeros((n, 0, box.dim))  # S[i]: the starts of state i
        if getattr(q_fa, "relevance_vectors_", None) is not None:
            self._rv.box = self.box
            C = self._rv.candidates(q_fa)
            if self.max_starts is not None and len(C) > self.max_starts:
                order = np.argsort(-_scores(q_fa, states, C), axis=1, kind="stable")
                S = C[order[:, : self.max_starts]]
            else:
                S = np.broadcast_to(C, (n,) + C.shape)
        if starts is not None:
            S = np.concatenate([S, starts[:, None, :]], axis=1)
        if S.shape[1] == 0:
            S = np.broadcast_to(box.centre, (n, 1, box.dim))
        A, q = self.ascend_grouped(q_fa, states, np.ascontiguousarray(S))
        best = np.argmax(q, axis=1)
        return A[np.arange(n), best], q[np.arange(n), best]


class EpsilonGreedyActions:
    """ε-greedy over a continuous action box: with probability ε a uniform random action in
    the box (exploration), otherwise the search's greedy action. ε follows an
    :class:`sbrl.policies.EpsilonGreedy` schedule (``advance()`` once per episode)."""

    def __init__(self, search: ActionSearch, exploration: EpsilonGreedy):
        self.search = search
        self.exploration = exploration

    @property
    def epsilon(self) -> float:
        return self.exploration.epsilon

    def advance(self) -> None:
        self.exploration.advance()

    def select(self, q_fa, state, rng: np.random.Generator, start=None) -> np.ndarray:
        """One draw decides explore/exploit (always), then one ``box.sample`` when exploring."""
        if rng.random() < self.exploration.epsilon:
            return self.search._box().sample(rng)
        return self.search.select(q_fa, state, rng, start)


def candidate_count(q_fa, action_dim: int) -> int:
    """|ã^(RVM)|: the number of distinct RV actions (Figure 5.6 counts two in 21 RVs)."""
    return int(len(rv_actions(q_fa, action_dim)))
