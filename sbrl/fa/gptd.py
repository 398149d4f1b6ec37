"""Online sparse Gaussian-process temporal-difference learning (GPTD).

Y. Engel, S. Mannor, R. Meir, "Bayes meets Bellman: the Gaussian process approach to
temporal difference learning", ICML 2003 (ref. [64] of the dissertation), and
"Reinforcement learning with Gaussian processes", ICML 2005 (Monte-Carlo GPTD / GPSARSA);
Y. Engel, P. Szabo, D. Volkinshtein, NIPS 2005 (octopus arm, ref. [65]).

Model
-----
A zero-mean GP prior over the value function, V ~ GP(0, k), and for every observed
transition (x_i, r_i, x_{i+1}) of an episode::

    r_i = V(x_i) − γ V(x_{i+1}) + N_i                      (Engel 2003, the GPTD model)

or, stacked over an episode, r = H v + N with the "TD matrix" H whose row i is
(0, …, 1, −γ, …, 0).  A transition into a terminal state has the row (0, …, 1), i.e. the
value after termination is 0 (Engel 2005, episodic tasks).  Two noise models:

* ``method="deterministic"`` (Engel 2003, deterministic transitions): N ~ N(0, σ0² I),
  independent per transition.
* ``method="monte_carlo"`` (Engel 2005, "MC-GPTD"): N = H ΔV with white residuals
  ΔV ~ N(0, σ0² I) of the discounted return, i.e. Cov N = σ0² H Hᵀ (tridiagonal,
  σ0²(1+γ²) on the diagonal, −γσ0² beside it).  On an episode that ends in a terminal
  state this is Monte-Carlo regression of the discounted returns.  With state-action
  inputs x = (s, a) this is the model of GPSARSA.

The exact posterior given t transitions (Engel 2003, GP posterior of the GPTD model)::

    v̂(x) = k(x)ᵀ α,             α = Hᵀ (H K Hᵀ + Σ)⁻¹ r
    p(x) = k(x,x) − k(x)ᵀ C k(x),  C = Hᵀ (H K Hᵀ + Σ)⁻¹ H

Sparsification (Engel 2003; Engel, Mannor, Meir 2004 "KRLS": the ALD test)
---------------------------------------------------------------------------
A dictionary D = {x̃_1..x̃_m} of inputs with Gram matrix K̃ is grown online.  A new input x
is approximated by its projection on the dictionary's feature images::

    a = K̃⁻¹ k̃(x),      δ = k(x,x) − k̃(x)ᵀ a          (approximate linear dependence)

x joins D iff δ > ν (ν = the "accuracy threshold"); then a = (0,…,0,1) and K̃⁻¹ grows by
the partitioned-inverse formula (as in KRLS)::

    K̃⁻¹ ← (1/δ) [[δ K̃⁻¹ + a aᵀ, −a], [−aᵀ, 1]]

Replacing k(x) by A k̃(x) (rows a_i) everywhere gives the sparse posterior
v̂(x) = k̃(x)ᵀ α̃, p(x) = k(x,x) − k̃(x)ᵀ C̃ k̃(x) with α̃ = Aᵀα, C̃ = AᵀCA, which is
updated recursively, one transition at a time, in O(m²).

Recursive update
----------------
Per transition, with h̃ = a_{t−1} − γ a_t (a_{t−1} zero-padded if x_t joined D; h̃ = a_{t−1}
for a terminal transition) and Δk̃ = K̃ h̃ = k̃(x_{t−1}) − γ k̃(x_t), Δk_tt = h̃ᵀ Δk̃
(the quantities of Engel's on-line sparse GPTD algorithms; for an added x_t this is Engel's
Δk_tt = a_{t−1}ᵀ(k̃(x_{t−1}) − 2γ k̃(x_t)) + γ² k_tt)::

    c̃_t = λ c̃_{t−1} + h̃ − C̃ Δk̃
    d_t = λ d_{t−1} + r_{t−1} − Δk̃ᵀ α̃
    s_t = σ_t² + Δk_tt − Δk̃ᵀ C̃ Δk̃ + 2λ Δk̃ᵀ c̃_{t−1} − λ γ_{t−1} σ0²
    α̃ ← α̃ + c̃_t d_t / s_t,        C̃ ← C̃ + c̃_t c̃_tᵀ / s_t

with, for the deterministic model, λ = 0 and σ_t² = σ0²; for Monte-Carlo GPTD,
λ = γ σ0² / s_{t−1} (0 at the first transition of an episode) and σ_t² = σ0²(1 + γ_t²)
(γ_t = 0 for the terminal transition).  λ carries the correlation of consecutive noise
terms, −γσ0².  (Derivation: this is the Kalman update of the dictionary values
u = V(D) ~ N(0, K̃) with mean K̃α̃ and covariance K̃ − K̃C̃K̃; for the MC model the state is
augmented with the not-yet-observed residual ΔV(x_t), whose posterior covariance with u is
K̃ c̃_t γσ0²/s_t.  With ν = 0 the recursion reproduces the batch formulas above exactly.)

Parameters of the dissertation
------------------------------
Ch. 4.2.1/4.2.2 and 6.3 give "accuracy threshold ν", "convergence threshold η", "initial
standard deviation σ0" and the RBF γ_k (mountain car ν = 0.1, η = 1e-4, σ0 = 0.1,
γ_k = 0.01; pole ν = 1e-5, η = 0.1, σ0 = 10, γ_k = 1e-5).

* ν is Engel's ALD accuracy threshold (as above).
* σ0 is read as the standard deviation of the GPTD noise N (the σ of Engel's model, the
  only standard deviation Engel's algorithms take as a parameter).  The other possible
  reading, the prior standard deviation of V, is available separately as ``signal_std``
  (k(x,x) = signal_std²); only the ratio σ0/signal_std affects the posterior mean.
* η has no counterpart in Engel's recursive GPTD, which has nothing to iterate to
  convergence.  Here ``eta`` leaves the posterior untouched and only sets ``converged_``
  when an episode changed α̃ by less than η (max-norm), for an agent that wants a stopping
  rule.
"""

from __future__ import annotations

import json

import numpy as np
from sklearn.base import BaseEstimator

from sbrl.kernels import RBFKernel

__all__ = ["GPTD", "rbf_kernel"]

_METHODS = ("deterministic", "monte_carlo")


def rbf_kernel(X, Y, gamma, lower=None, upper=None, signal_std=1.0):
    """k(x, y) = signal_std² · exp(−γ ‖x̃ − ỹ‖²) with the RVMs' kernel and normalisation
    (:class:`sbrl.kernels.RBFKernel`), so γ_k means the same for every function approximator."""
    bounds = None if lower is None else (lower, upper)
    return signal_std ** 2 * RBFKernel(gamma=gamma, bounds=bounds)(X, Y)


class GPTD(BaseEstimator):
    """Online sparse GPTD value (or, with x = (s, a), action-value) estimator.

    Parameters
    ----------
    gamma : float
        RBF kernel parameter γ_k (ignored when ``kernel`` is given).
    bounds : (array_like, array_like) or None
        ``(lower, upper)`` of the inputs; the RBF kernel works on inputs standardised by the
        uniform moments of the bounds, x̃ = (x − centre)·√12/(upper − lower) with centre =
        (lower + upper)/2 (:mod:`sbrl.kernels`).  None: raw inputs.
    nu : float
        ALD accuracy threshold ν ≥ 0; an input joins the dictionary iff δ > ν.  ν = 0 means
        no sparsification (only numerically dependent inputs, δ ≤ 1e-10·k(x,x), such as
        repeated states, are left out; they are represented exactly anyway).
    sigma0 : float
        Noise standard deviation σ0 > 0 of the GPTD model (see module docstring).
    discount : float
        γ in [0, 1].
    kernel : callable or None
        ``kernel(X, Y) -> (len(X), len(Y))`` matrix on raw inputs, replacing the RBF (e.g.
        an ``sbrl.kernels`` kernel, or a product kernel over state and action columns).
    method : {"deterministic", "monte_carlo"}
        Engel 2003's deterministic-transition model or Engel 2005's MC-GPTD (GPSARSA).
    signal_std : float
        Prior standard deviation of V for the built-in RBF kernel (k(x,x) = signal_std²).
    eta : float or None
        Convergence threshold η: ``converged_`` becomes True when an episode changed α̃ by
        less than η in max-norm.  Does not affect learning.

    Attributes
    ----------
    dictionary_ : ndarray (m, d)
        Dictionary inputs (raw units).
    alpha_ : ndarray (m,)
        Posterior mean weights α̃: v̂(x) = k̃(x)ᵀ α̃.
    C_ : ndarray (m, m)
        C̃: p(x) = k(x,x) − k̃(x)ᵀ C̃ k̃(x).
    K_inv_ : ndarray (m, m)
        K̃⁻¹.
    n_bases_ : int
        m.
    n_updates_ : int
        Transitions processed.
    last_delta_ : float
        δ of the last input subjected to the ALD test.
    alpha_change_ : float
        max |Δα̃| since the current (or last) episode started.
    converged_ : bool
    """

    def __init__(self, gamma=1.0, bounds=None, nu=0.1, sigma0=0.1, discount=0.99,
                 kernel=None, method="deterministic", signal_std=1.0, eta=None):
        self.gamma = gamma
        self.bounds = bounds
        self.nu = nu
        self.sigma0 = sigma0
        self.discount = discount
        self.kernel = kernel
        self.method = method
        self.signal_std = signal_std
        self.eta = eta

    # ------------------------------------------------------------------ set-up
    def _validate(self):
        if self.kernel is None and not (np.isscalar(self.gamma) and self.gamma > 0):
            raise ValueError(f"gamma must be > 0, got {self.gamma!r}")
        if self.kernel is not None and not callable(self.kernel):
            raise ValueError("kernel must be callable kernel(X, Y) -> matrix or None")
        if not (np.isscalar(self.nu) and self.nu >= 0):
            raise ValueError(f"nu must be >= 0, got {self.nu!r}")
        if not (np.isscalar(self.sigma0) and self.sigma0 > 0):
            raise ValueError(f"sigma0 must be > 0, got {self.sigma0!r}")
        if not (np.isscalar(self.discount) and 0 <= self.discount <= 1):
            raise ValueError(f"discount must be in [0, 1], got {self.discount!r}")
        if self.method not in _METHODS:
            raise ValueError(f"method must be one of {_METHODS}, got {self.method!r}")
        if not (np.isscalar(self.signal_std) and self.signal_std > 0):
            raise ValueError(f"signal_std must be > 0, got {self.signal_std!r}")
        if self.eta is not None and not (np.isscalar(self.eta) and self.eta > 0):
            raise ValueError(f"eta must be > 0 or None, got {self.eta!r}")
        if self.bounds is not None:
            lo, hi = (np.asarray(b, dtype=float) for b in self.bounds)
            if np.any(~np.isfinite(hi - lo)) or np.any(hi <= lo):
                raise ValueError("bounds must be finite with upper > lower for every input")

    def _k(self, X, Y):
        if self.kernel is not None:
            return np.asarray(self.kernel(np.atleast_2d(X), np.atleast_2d(Y)), dtype=float)
        return self.signal_std ** 2 * self._rbf()(X, Y)  # rbf_kernel(X, Y, γ, lower, upper, signal_std)

    def _rbf(self):
        """The RBF of :func:`rbf_kernel` with this model's γ and bounds, built once (its
        parameters are validated and derived on construction, and bounds given as a config
        list are slow to read) and again whenever ``gamma`` or ``bounds`` is reassigned."""
        rbf = self.__dict__.get("_rbf_kernel")
        if rbf is None or rbf.gamma is not self.gamma or rbf.bounds is not self.bounds:
            rbf = self.__dict__["_rbf_kernel"] = RBFKernel(gamma=self.gamma, bounds=self.bounds)
        return rbf

    def _kdiag(self, X):
        if self.kernel is None:
            return np.full(X.shape[0], float(self.signal_std) ** 2)
        return np.array([self._k(x[None], x[None])[0, 0] for x in X])

    def _init_state(self, d):
        self._validate()
        self.dictionary_ = np.empty((0, d))
        self.alpha_ = np.zeros(0)
        self.C_ = np.zeros((0, 0))
        self.K_inv_ = np.zeros((0, 0))
        self.n_updates_ = 0
        self.last_delta_ = np.nan
        self.alpha_change_ = 0.0
        self.converged_ = False
        self._episode = None

    @property
    def n_bases_(self):
        return self.dictionary_.shape[0]

    # ----------------------------------------------------------------- ALD test
    def _ald(self, x):
        """Project x on the dictionary; add it if δ > ν (Engel 2003; KRLS).

        Returns (a, k_new, k_old, added): coefficients a (new size), k̃(x) against the
        updated dictionary, k̃(x) against the dictionary before, and whether x was added.
        """
        k_old = self._k(self.dictionary_, x[None])[:, 0]
        k_tt = float(self._kdiag(x[None])[0])  # k(x, x): signal_std² for the RBF
        m = k_old.size
        if m == 0:
            a_old, delta = np.zeros(0), k_tt
        else:
            a_old = self.K_inv_ @ k_old  # a = K̃⁻¹ k̃(x)
            delta = k_tt - float(k_old @ a_old)  # δ = k(x,x) − k̃(x)ᵀ a
        self.last_delta_ = delta
        if delta > self.nu and delta > 1e-10 * k_tt:
            # Partitioned inverse of [[K̃, k̃], [k̃ᵀ, k_tt]] (KRLS).
            K_inv = np.empty((m + 1, m + 1))
            K_inv[:m, :m] = self.K_inv_ + np.outer(a_old, a_old) / delta
            K_inv[:m, m] = K_inv[m, :m] = -a_old / delta
            K_inv[m, m] = 1.0 / delta
            self.K_inv_ = K_inv
            self.dictionary_ = np.vstack([self.dictionary_, x[None]])
            # The new basis has zero weight and zero C̃ row/column: no past row of H̃
            # involves it (Engel's "α̃ = (α̃; 0), C̃ = [[C̃, 0], [0, 0]]").
            self.alpha_ = np.append(self.alpha_, 0.0)
            C = np.zeros((m + 1, m + 1))
            C[:m, :m] = self.C_
            self.C_ = C
            a = np.zeros(m + 1)
            a[m] = 1.0
            return a, np.append(k_old, k_tt), k_old, True
        return a_old, k_old, k_old, False

    # ---------------------------------------------------------------- episodes
    def start_episode(self):
        """Forget the previous state: the next :meth:`update` starts a new episode."""
        if not hasattr(self, "dictionary_"):
            return self
        self._end_episode()
        return self

    def _end_episode(self):
        if self._episode is not None:
            self.converged_ = self.eta is not None and self.alpha_change_ < self.eta
        self._episode = None

    def _begin_episode(self, x):
        a, k, _, _ = self._ald(x)
        self._episode = dict(
            x=x.copy(), a=a, k=k,
            c=np.zeros(self.n_bases_), d=0.0, s_inv=0.0, gamma_prev=0.0,
            alpha0=self.alpha_.copy(),
        )
        self.alpha_change_ = 0.0

    def update(self, x, r, x_next=None, terminal=False):
        """Process one transition (x_t, r_t, x_{t+1}) of the current episode.

        ``x`` and ``x_next`` are input vectors (state, or state-action features for
        GPSARSA).  Within an episode ``x`` must equal the previous call's ``x_next``.
        ``terminal=True`` means x_{t+1} is terminal (its value is 0; ``x_next`` is ignored)
        and ends the episode; the next call starts a new one.
        """
        x = np.asarray(x, dtype=float).ravel()
        if not hasattr(self, "dictionary_"):
            self._init_state(x.size)
        if x.size != self.dictionary_.shape[1]:
            raise ValueError(f"x must have {self.dictionary_.shape[1]} entries, got {x.size}")
        if not terminal:
            if x_next is None:
                raise ValueError("x_next is required unless terminal=True")
            x_next = np.asarray(x_next, dtype=float).ravel()
            if x_next.size != x.size:
                raise ValueError(f"x_next must have {x.size} entries, got {x_next.size}")
        r = float(r)
        if not np.isfinite(r):
            raise ValueError(f"r must be finite, got {r!r}")

        if self._episode is None:
            self._begin_episode(x)
        elif not np.array_equal(self._episode["x"], x):
            raise ValueError("x must equal the previous x_next within an episode; "
                             "call start_episode() to begin a new one")
        ep = self._episode
        g = self.discount
        sigma2 = float(self.sigma0) ** 2
        m_old = self.n_bases_
        a_prev = ep["a"]  # a_{t−1}, against the dictionary of time t−1 (size m_old)
        k_prev = ep["k"]  # k̃_{t−1}(x_{t−1})

        if terminal:
            g_t = 0.0
            h = a_prev.copy()  # terminal row of H: (…, 1), V after termination is 0
            dk = k_prev.copy()
            a_t = k_t = None
        else:
            g_t = g
            a_t, k_t, k_t_old, added = self._ald(x_next)
            m = self.n_bases_
            # h̃ = a_{t−1} − γ a_t  (a_{t−1} zero-padded when x_t joined the dictionary)
            h = -g * a_t
            h[:m_old] += a_prev
            # Δk̃ = K̃ h̃ = k̃(x_{t−1}) − γ k̃(x_t).  Its entry for a just-added basis only
            # enters Δk_tt (α̃, C̃, c̃ are zero there); with it Δk_tt = h̃ᵀΔk̃ equals Engel's
            # a_{t−1}ᵀ(k̃(x_{t−1}) − 2γ k̃(x_t)) + γ² k_tt.
            dk = np.empty(m)
            dk[:m_old] = k_prev - g * k_t_old
            if added:
                dk[m_old] = a_prev @ k_t_old - g * k_t[-1]
        m = self.n_bases_
        c_prev = np.zeros(m)
        c_prev[: ep["c"].size] = ep["c"]

        dk_tt = float(h @ dk)  # Δk_tt = h̃ᵀ K̃ h̃
        C_dk = self.C_ @ dk
        if self.method == "monte_carlo":
            # λ = γ σ0² / s_{t−1}, with the γ of the previous row (0 at an episode's start)
            lam = ep["gamma_prev"] * sigma2 * ep["s_inv"]
            noise = sigma2 * (1.0 + g_t ** 2)  # Var N_t = σ0²(1 + γ_t²)
        else:
            lam = 0.0
            noise = sigma2
        c = lam * c_prev + h - C_dk                                   # c̃_t
        d = lam * ep["d"] + r - float(dk @ self.alpha_)               # d_t
        s = (noise + dk_tt - float(dk @ C_dk) + 2.0 * lam * float(dk @ c_prev)
             - lam * ep["gamma_prev"] * sigma2)                        # s_t
        if not s > 0:
            raise FloatingPointError(f"GPTD innovation variance s_t = {s} is not positive")
        self.alpha_ = self.alpha_ + c * (d / s)                         # α̃_t
        self.C_ = self.C_ + np.outer(c, c) / s                           # C̃_t
        self.n_updates_ += 1

        change = np.abs(self.alpha_.copy())
        change[: ep["alpha0"].size] = np.abs(self.alpha_[: ep["alpha0"].size] - ep["alpha0"])
        self.alpha_change_ = float(change.max()) if change.size else 0.0

        if terminal:
            self._end_episode()
        else:
            ep.update(x=x_next.copy(), a=a_t, k=k_t, c=c, d=d, s_inv=1.0 / s, gamma_prev=g_t)
        return self

    def update_episode(self, X, rewards, terminal=True):
        """Process a trajectory: ``X`` has ``len(rewards) + 1`` rows x_0..x_T; ``terminal``
        says whether x_T is terminal.  Starts (and, if terminal, ends) an episode."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        rewards = np.asarray(rewards, dtype=float).ravel()
        if X.shape[0] != rewards.size + 1:
            raise ValueError(f"X must have len(rewards) + 1 = {rewards.size + 1} rows, "
                             f"got {X.shape[0]}")
        self.start_episode()
        for t, r in enumerate(rewards):
            last = t == rewards.size - 1
            self.update(X[t], r, X[t + 1], terminal=terminal and last)
        return self

    # --------------------------------------------------------------- prediction
    def predict(self, X, return_std=False):
        """Posterior mean v̂(x) = k̃(x)ᵀα̃ (and std √p(x), p = k(x,x) − k̃ᵀC̃k̃)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if not hasattr(self, "dictionary_") or self.n_bases_ == 0:
            mean = np.zeros(X.shape[0])
            if not return_std:
                return mean
            prior = self._kdiag(X)
            return mean, np.sqrt(prior)
        Kx = self._k(X, self.dictionary_)
        mean = Kx @ self.alpha_
        if not return_std:
            return mean
        prior = self._kdiag(X)
        var = prior - np.einsum("ij,jk,ik->i", Kx, self.C_, Kx)
        return mean, np.sqrt(np.maximum(var, 0.0))

    def ald_delta(self, X):
        """δ(x) = k(x,x) − k̃(x)ᵀK̃⁻¹k̃(x) of each row against the current dictionary."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        prior = self._kdiag(X)
        if not hasattr(self, "dictionary_") or self.n_bases_ == 0:
            return prior
        Kx = self._k(X, self.dictionary_)
        return prior - np.einsum("ij,jk,ik->i", Kx, self.K_inv_, Kx)

    # ------------------------------------------------------------- persistence
    def save_npz(self, path):
        """Save to a plain ``.npz`` (no pickle): ``__class__``, hyperparameters as JSON in
        ``__params__``, and the posterior (dictionary_, alpha_, C_, K_inv_) as arrays.
        The current episode is not saved: after loading, the next update starts one."""
        params = _params_json(self)
        arrays = {}
        if hasattr(self, "dictionary_"):
            arrays = dict(dictionary=self.dictionary_, alpha=self.alpha_, C=self.C_,
                          K_inv=self.K_inv_, n_updates=np.int64(self.n_updates_),
                          alpha_change=np.float64(self.alpha_change_),
                          converged=np.bool_(self.converged_))
        np.savez(path, __class__=np.array(type(self).__name__),
                 __params__=np.array(json.dumps(params)), **arrays)

    @classmethod
    def load_npz(cls, path):
        """Rebuild a model saved by :meth:`save_npz`."""
        with np.load(path, allow_pickle=False) as z:
            if str(z["__class__"]) != cls.__name__:
                raise ValueError(f"{path} holds a {z['__class__']} snapshot, not {cls.__name__}")
            model = cls(**_params_from_json(str(z["__params__"])))
            if "dictionary" in z.files:
                model._init_state(z["dictionary"].shape[1])
                model.dictionary_ = z["dictionary"].copy()
                model.alpha_ = z["alpha"].copy()
                model.C_ = z["C"].copy()
                model.K_inv_ = z["K_inv"].copy()
                model.n_updates_ = int(z["n_updates"])
                model.alpha_change_ = float(z["alpha_change"])
                model.converged_ = bool(z["converged"])
        return model


def _jsonable(value):
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (str, bytes)) or value is None:
        return value
    if hasattr(value, "items"):  # e.g. OmegaConf DictConfig
        return {str(k): _jsonable(v) for k, v in value.items()}
    if hasattr(value, "__iter__"):  # lists, tuples, OmegaConf ListConfig
        return [_jsonable(v) for v in value]
    return value


def _params_json(est):
    """Hyperparameters as JSON-able values; a kernel must be None or offer ``to_dict()``
    (the kernels of :mod:`sbrl.kernels` do)."""
    params = est.get_params(deep=False)
    kernel = params.get("kernel")
    if kernel is not None:
        if not hasattr(kernel, "to_dict"):
            raise ValueError("kernel: a plain callable cannot be saved; use an sbrl.kernels "
                             "kernel (it has to_dict) or the built-in RBF")
        params["kernel"] = kernel.to_dict()
    return _jsonable(params)


def _params_from_json(text):
    params = json.loads(text)
    if isinstance(params.get("kernel"), dict):
        from sbrl.kernels import kernel_from_dict  # only needed for a saved custom kernel

        params["kernel"] = kernel_from_dict(params["kernel"])
    return params
