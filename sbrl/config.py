"""Structured configs: the schema of every config group, registered in Hydra's ConfigStore.

Every YAML file under ``conf/`` names its schema in its defaults list (``- rvm_schema``), so
Hydra type-checks each value and rejects unknown keys while it composes the config — a typo
or a wrong type is an error before anything runs. Value checks (a kernel width must be
positive, a buffer size non-negative) live in the dataclasses' ``__post_init__``, which
:func:`validate` triggers by converting each group to its dataclass. Both kinds of error
name the offending key (``fa.gamma``), so the command line can print them on one line.

The top-level :class:`Config` lists every key an experiment may set; the groups whose
content differs by choice (``fa``, ``env``, ``agent``, ``exploration``) are typed ``Any``
there and get their schema from the option file.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, ListConfig, OmegaConf

from sbrl.seeding import MAX_SEED

#: The profiles: ``paper`` is the dissertation's scale, ``smoke`` shrinks the counts only.
PROFILES = ("paper", "smoke")
#: The reading every figure's report argues for from the text (conf/reading/primary.yaml).
PRIMARY = "primary"


class ConfigValueError(ValueError):
    """A config value is out of range. ``key`` is its path relative to its group."""

    def __init__(self, key: str, message: str):
        super().__init__(f"{key} {message}")
        self.key = key
        self.message = message


def _require(ok: bool, key: str, message: str) -> None:
    if not ok:
        raise ConfigValueError(key, message)


def _positive(obj: Any, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        _require(value > 0, name, f"must be > 0 (got {value})")


def _non_negative(obj: Any, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        _require(value >= 0, name, f"must be >= 0 (got {value})")


def _beta_memory(obj: Any) -> None:
    m = obj.beta_memory
    ok = m is None or m == 0 or 1 <= m < float("inf")
    _require(ok, "beta_memory", f"must be null, 0 or a finite number >= 1 (got {m})")


def _check_bounds(bounds: Any, key: str = "bounds") -> None:
    """``bounds`` is None or a pair (lower, upper) of equal-length sequences, lower < upper."""
    if bounds is None:
        return
    _require(len(bounds) == 2, key, f"must be a pair [lower, upper] (got {list(bounds)})")
    lower, upper = bounds
    _require(len(lower) == len(upper), key, "lower and upper must have the same length")
    for lo, hi in zip(lower, upper):
        _require(lo < hi, key, f"needs lower < upper in every dimension (got {lo} >= {hi})")


# --------------------------------------------------------------------------------------
# Function approximators (conf/fa/)
# --------------------------------------------------------------------------------------
@dataclass
class KernelFields:
    """The kernel hyperparameters every kernel FA shares: an RBF on normalised inputs."""

    kernel: str = "rbf"
    gamma: float = 1.0
    bounds: Optional[List[List[float]]] = None

    def __post_init__(self) -> None:
        _require(self.kernel == "rbf", "kernel", f"must be 'rbf' in a config (got {self.kernel!r})")
        _positive(self, "gamma")
        _check_bounds(self.bounds)


@dataclass
class RVMFields(KernelFields):
    """The fields every RVM config shares.

    ``bias`` is on: section 2.5 writes f(x) = Σ w_n k(x, x_n) + b with φ(x_n) = [1, φ_1(x_n),
    …]. ``max_iter`` 100 and ``tol`` 1e-5 are the dissertation's ("maximum 100 iterations",
    "tolerance 1e-5", sections 4.2.1-4.2.2); the library's own default runs to convergence.
    ``max_cosine``: the near-duplicate guard (the text does not say how near-duplicate bases
    are treated; 0.999 is the reference implementation's alignment test; the library's own
    default, 1 − 1e-9, refuses only copies equal to rounding)."""

    bias: bool = True
    max_iter: int = 100
    tol: float = 1e-5
    max_cosine: float = 0.999

    def __post_init__(self) -> None:
        super().__post_init__()
        _positive(self, "max_iter", "tol")
        _require(0.0 < self.max_cosine <= 1.0, "max_cosine", f"must be in (0, 1] (got {self.max_cosine})")


@dataclass
class RVMConf(RVMFields):
    """:class:`sbrl.fa.RVM`, the fast sequential RVM (Tipping & Faul 2003). ``beta_schedule``:
    when β is re-estimated (the text does not say; see :mod:`sbrl.fa.sequential`)."""

    _target_: str = "sbrl.fa.RVM"
    beta_schedule: str = "converged"

    def __post_init__(self) -> None:
        super().__post_init__()
        _require(self.beta_schedule in ("converged", "reference"), "beta_schedule",
                 f"must be 'converged' or 'reference' (got {self.beta_schedule!r})")


@dataclass
class FixedBasisRVMConf(RVMFields):
    """:class:`sbrl.fa.FixedBasisRVM` (fRVM, section 6.2.1); ``basis`` is (k, d) inputs
    (null: the training inputs)."""

    _target_: str = "sbrl.fa.FixedBasisRVM"
    basis: Optional[List[List[float]]] = None


@dataclass
class OnlineRVMConf(RVMConf):
    """:class:`sbrl.fa.OnlineRVM`: oRVM with ``buffer_size=0``, boRVM with ``l > 0``.

    ``bias`` is off: section 3.1's incremental and decremental steps manage Φ as the square
    kernel matrix of the stored samples, Φ_ji = k(x_j, x_i), with no bias row or column."""

    _target_: str = "sbrl.fa.OnlineRVM"
    bias: bool = False
    buffer_size: int = 0

    def __post_init__(self) -> None:
        super().__post_init__()
        _non_negative(self, "buffer_size")


@dataclass
class MultiOutputRVMConf(OnlineRVMConf):
    """:class:`sbrl.fa.MultiOutputRVM` (moRVM, section 3.1.2)."""

    _target_: str = "sbrl.fa.MultiOutputRVM"
    n_outputs: Optional[int] = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.n_outputs is not None:
            _positive(self, "n_outputs")


@dataclass
class MLPQNetworkConf:
    """:class:`sbrl.fa.nn.MLPQNetwork`: tanh MLP trained by scaled conjugate gradient."""

    _target_: str = "sbrl.fa.nn.MLPQNetwork"
    hidden: List[int] = field(default_factory=lambda: [20, 20])
    scg_iterations: int = 20
    bounds: Optional[List[List[float]]] = None
    warm_start: bool = True

    def __post_init__(self) -> None:
        _require(all(h > 0 for h in self.hidden), "hidden", f"must be positive layer sizes (got {list(self.hidden)})")
        _positive(self, "scg_iterations")
        _check_bounds(self.bounds)


@dataclass
class GPTDConf:
    """:class:`sbrl.fa.gptd.GPTD`: online sparse GPTD (Engel, Mannor & Meir 2003, 2005)."""

    _target_: str = "sbrl.fa.gptd.GPTD"
    gamma: float = 1.0
    bounds: Optional[List[List[float]]] = None
    nu: float = 0.1
    sigma0: float = 0.1
    eta: Optional[float] = None
    discount: float = 0.99
    method: str = "deterministic"

    def __post_init__(self) -> None:
        _positive(self, "gamma", "sigma0")
        _non_negative(self, "nu")
        _require(0 <= self.discount <= 1, "discount", f"must be in [0, 1] (got {self.discount})")
        _require(self.method in ("deterministic", "monte_carlo"), "method",
                 f"must be 'deterministic' or 'monte_carlo' (got {self.method!r})")
        _check_bounds(self.bounds)


# --------------------------------------------------------------------------------------
# Exploration (conf/exploration/) and agents (conf/agent/)
# --------------------------------------------------------------------------------------
@dataclass
class DecayConf:
    """An exploration parameter decaying as max(end, start · factor^t); give ``factor`` or
    ``steps`` (then factor = (end/start)^(1/steps)). See :class:`sbrl.policies.ExponentialDecay`."""

    start: float = 1.0
    end: float = 0.1
    factor: Optional[float] = None
    steps: Optional[int] = None

    def __post_init__(self) -> None:
        _positive(self, "start", "end")
        _require(self.factor is not None or self.steps is not None, "factor", "or steps must be set")
        if self.factor is not None:
            _require(0 < self.factor <= 1, "factor", f"must be in (0, 1] (got {self.factor})")
        if self.steps is not None:
            _positive(self, "steps")


@dataclass
class EpsilonGreedyConf(DecayConf):
    """ε-greedy (:class:`sbrl.policies.EpsilonGreedy`); ε stays in (0, 1]."""

    _target_: str = "sbrl.policies.EpsilonGreedy"

    def __post_init__(self) -> None:
        super().__post_init__()
        _require(self.start <= 1, "start", f"must be in (0, 1] (got {self.start})")
        _require(self.end <= 1, "end", f"must be in (0, 1] (got {self.end})")


@dataclass
class SoftmaxConf(DecayConf):
    """Boltzmann exploration (:class:`sbrl.policies.Softmax`), temperature τ decaying."""

    _target_: str = "sbrl.policies.Softmax"
    start: float = 3.0
    end: float = 0.005


@dataclass
class FittedQConf:
    """The minibatch fitted-Q agent (Algorithm 2) and its named heuristics."""

    kind: str = "fitted_q"
    discount: float = 0.99
    n_minibatches: int = 200
    samples_per_minibatch: int = 1000
    #: Train the same model in place (neural fitted Q) instead of a fresh one per minibatch.
    warm_start: bool = False
    filter: str = "rmse"          # sbrl.heuristics.FILTERS (rmse_relative: reading tau_relative)
    filter_threshold: float = 1.0  # τ of the RMSE filter (rmse_relative: a multiple of std(y))
    blend: str = "union"          # sbrl.heuristics.BLENDS
    blend_c: float = 1.0          # c of w <- (1 - c) w + c w_new
    #: the FA's RVs the new RVM does not keep: "fade" ((1 - c) w) or "zero" (reading discard_zero)
    blend_discarded: str = "fade"
    transfer: str = "accumulated"  # sbrl.heuristics.TRANSFERS (latest: reading transfer_latest)
    #: whose Q the Bellman target y = r + γ max_a Q(s', a) takes: the target FA ("fa") or
    #: the last accepted minibatch RVM ("last_rvm", reading target_last_rvm)
    bellman_target: str = "fa"

    def __post_init__(self) -> None:
        from sbrl.heuristics import BLENDS, FILTERS, TRANSFERS

        _require(0 <= self.discount <= 1, "discount", f"must be in [0, 1] (got {self.discount})")
        _positive(self, "n_minibatches", "samples_per_minibatch", "filter_threshold")
        _require(0 < self.blend_c <= 1, "blend_c", f"must be in (0, 1] (got {self.blend_c})")
        choices = (("filter", FILTERS), ("blend", BLENDS), ("transfer", TRANSFERS),
                   ("blend_discarded", ("fade", "zero")), ("bellman_target", ("fa", "last_rvm")))
        for key, table in choices:
            value = getattr(self, key)
            _require(value in table, key, f"must be one of {sorted(table)} (got {value!r})")


#: Practice (sbrl.practice): how its samples are collected, and what the RVMs predict.
PRACTICE_MODES = ("random", "dynamics")
PRACTICE_TARGETS = ("next", "change")


@dataclass
class PracticeConf:
    """The practice stage of Algorithm 3 (§6.2.2; :mod:`sbrl.practice`), the ``practice``
    group (``practice=random|dynamics_next|dynamics_change``), placed at ``agent.practice``
    of an fRVM-RL arm. ``mode``: ``random`` (states uniform in the box ``state_low`` …
    ``state_high``, None: the env's state bounds; a uniformly random action each) or
    ``dynamics`` (random-action episodes of the env, restarted on termination or after
    ``episode_steps``, None: the env's registered limit); ``target``: ``next`` (z = s′) or
    ``change`` (z = s′ − s); ``n_samples``: L; ``gamma``, ``max_iter``, ``tol``: the practice
    RVM's γ_k, iteration cap and tolerance; ``initial_weights``: the fRVM's w_0, ``practice``
    (Algorithm 3's w_practice: the mean of the per-dimension predictors) or ``zero``.

    Its errors name the key as ``practice.<key>`` (:func:`validate` adds the ``agent.``)."""

    mode: str = "random"
    target: str = "change"
    n_samples: int = 1000
    state_low: Optional[List[float]] = None
    state_high: Optional[List[float]] = None
    episode_steps: Optional[int] = None
    gamma: float = 1.0
    max_iter: int = 100
    tol: float = 1e-5
    initial_weights: str = "practice"

    def __post_init__(self) -> None:
        def need(ok: bool, key: str, message: str) -> None:
            _require(ok, f"practice.{key}", message)

        need(self.mode in PRACTICE_MODES, "mode", f"must be one of {', '.join(PRACTICE_MODES)} (got {self.mode!r})")
        need(self.target in PRACTICE_TARGETS, "target",
             f"must be one of {', '.join(PRACTICE_TARGETS)} (got {self.target!r})")
        need(self.n_samples >= 1, "n_samples", f"(L, the number of practice samples) must be >= 1 (got {self.n_samples})")
        need(self.gamma > 0, "gamma", f"(the practice RVM's gamma_k) must be > 0 (got {self.gamma})")
        need(self.max_iter >= 1, "max_iter", f"must be >= 1 (got {self.max_iter})")
        need(self.tol > 0, "tol", f"must be > 0 (got {self.tol})")
        need(self.episode_steps is None or self.episode_steps >= 1, "episode_steps",
             f"must be >= 1 (got {self.episode_steps})")
        need(self.initial_weights in ("practice", "zero"), "initial_weights",
             f"must be practice or zero (got {self.initial_weights!r})")
        need((self.state_low is None) == (self.state_high is None), "state_low",
             "and state_high must be given together")
        if self.state_low is not None:
            need(len(self.state_low) == len(self.state_high), "state_low", "and state_high must have the same length")
            for lo, hi in zip(self.state_low, self.state_high):
                need(lo < hi, "state_low", f"must be below state_high in every dimension (got {lo} >= {hi})")


@dataclass
class FRVMRLConf(FittedQConf):
    """fRVM-RL (Algorithm 3; :mod:`sbrl.agents.frvm_rl`): the fitted-Q agent whose FA is a
    :class:`sbrl.fa.FixedBasisRVM` on the practised basis (``fa=frvm``), blended as
    w ← (1 − c) w_t + c w_{t+1} with c = ``blend_c``; no filter and no transfer (Algorithm 3
    has neither). ``practice``: the ``practice`` group's :class:`PracticeConf`."""

    kind: str = "frvm_rl"
    filter: str = "accept_all"
    blend: str = "union"
    blend_c: float = 0.2
    transfer: str = "none"
    practice: Any = None

    def __post_init__(self) -> None:
        super().__post_init__()
        _require(isinstance(self.practice, PracticeConf), "practice",
                 "is missing: choose practice=random, dynamics_next or dynamics_change")
        _require(self.blend == "union", "blend", f"must be union for fRVM-RL (got {self.blend!r})")
        _require(self.transfer == "none", "transfer", f"must be none for fRVM-RL: its basis is fixed (got {self.transfer!r})")
        _require(not self.warm_start, "warm_start", "must be false for fRVM-RL (a fresh fRVM fits every minibatch)")


@dataclass
class OnlineAgentConf:
    """An online agent (GPTD; chapter 3's online SARSA) run in minibatch-sized chunks."""

    kind: str = "online"
    discount: float = 0.99
    n_minibatches: int = 200
    samples_per_minibatch: int = 1000

    def __post_init__(self) -> None:
        _require(0 <= self.discount <= 1, "discount", f"must be in [0, 1] (got {self.discount})")
        _positive(self, "n_minibatches", "samples_per_minibatch")


@dataclass
class EvaluationConf:
    """Greedy evaluation episodes after every minibatch, from fixed start states."""

    n_start_states: int = 10
    start_seed: int = 12345
    max_steps: int = 1000
    metric: str = "steps"  # steps (to the goal) | mean_reward (per step)

    def __post_init__(self) -> None:
        _positive(self, "n_start_states", "max_steps")
        _require(self.metric in ("steps", "mean_reward", "return"), "metric",
                 f"must be steps, mean_reward or return (got {self.metric!r})")


# --------------------------------------------------------------------------------------
# Environments (conf/env/)
# --------------------------------------------------------------------------------------
@dataclass
class EnvConf:
    """A gymnasium environment by id (``sbrl/...`` ids are registered by ``sbrl.envs``)."""

    id: str = MISSING
    kwargs: Dict[str, Any] = field(default_factory=dict)
    #: Overrides the registered episode limit when set.
    max_episode_steps: Optional[int] = None

    def __post_init__(self) -> None:
        import gymnasium

        import sbrl.envs  # noqa: F401  (registers the sbrl/ ids)

        _require(self.id in gymnasium.registry, "id", f"is not a registered environment (got {self.id!r})")
        if self.max_episode_steps is not None:
            _positive(self, "max_episode_steps")


# --------------------------------------------------------------------------------------
# Regression data for the figures without RL (fig-3.1, fig-6.2)
# --------------------------------------------------------------------------------------
@dataclass
class CurveDataConf:
    """Noisy samples of Tipping's sinc (and, for a 2-D output, a second curve).

    ``outputs`` lists curve names of :data:`sbrl.datasets.CURVES`.
    """

    outputs: List[str] = field(default_factory=lambda: ["sinc"])
    n_samples: int = 100
    noise_std: float = 0.1
    low: float = -10.0
    high: float = 10.0
    spacing: str = "even"
    n_test: int = 1000

    def __post_init__(self) -> None:
        from sbrl.datasets import CURVES

        for name in self.outputs:
            _require(name in CURVES, "outputs", f"has unknown curve {name!r} (known: {sorted(CURVES)})")
        _require(self.spacing in ("even", "uniform"), "spacing", f"must be 'even' or 'uniform' (got {self.spacing!r})")
        _positive(self, "n_samples", "n_test")
        _non_negative(self, "noise_std")
        _require(self.low < self.high, "low", f"must be < high (got {self.low} >= {self.high})")


# --------------------------------------------------------------------------------------
# Chapter 3's online RVM-RL, Algorithm 1 (conf/agent/online_sarsa.yaml; fa=orvm_rl, morvm_rl)
# --------------------------------------------------------------------------------------
@dataclass
class OnlineRVMRLConf(OnlineRVMConf):
    """``fa=orvm_rl`` (schema-only option, no YAML): :class:`sbrl.fa.OnlineRVM` as the FA of
    online RVM-RL, with its noise-precision handling exposed (``beta_init``, ``fit_beta``,
    ``beta_memory``; see the OnlineRVM docstring). Arms set the kernel width and buffer size.

    ``beta_memory`` is 0 here: β is estimated from the stored samples only (eq. 2.14 on the
    oRVM's Φ of RVs and buffer), not from the residuals of forgotten samples, which under
    Algorithm 1's refreshed TD targets are stale and make β collapse (OnlineRVM docstring;
    pilots in conf/experiment/fig_3_3.yaml). The price: with a kernel broad against one step
    of the agent, the near-exact fits diverge (the fig-3.3 and fig-3.4 reports)."""

    beta_init: Optional[float] = None
    fit_beta: bool = True
    beta_memory: Optional[float] = 0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.beta_init is not None:
            _positive(self, "beta_init")
        _beta_memory(self)


@dataclass
class MultiOutputRVMRLConf(MultiOutputRVMConf, OnlineRVMRLConf):
    """``fa=morvm_rl``: :class:`sbrl.fa.MultiOutputRVM` as moRVM-RL's FA (eq. 3.1), one output
    per action (``n_outputs`` None: set from the env), with the noise-precision fields and
    checks of :class:`OnlineRVMRLConf` (``beta_memory`` 0)."""


@dataclass
class OnlineSARSAConf:
    """:mod:`sbrl.agents.online_sarsa` (Algorithm 1), or its GPSARSA baseline (``kind: gptd``,
    :class:`sbrl.agents.gptd.GPTDAgent`), run for ``n_episodes`` of ``steps_per_episode``."""

    kind: str = "online_sarsa"   # online_sarsa | gptd
    discount: float = 0.99
    n_episodes: int = 500
    steps_per_episode: int = 500
    rule: str = "sarsa"          # sarsa | q_learning (the TD target of section 3.2)
    refresh_targets: bool = True  # t_RV = Q(X_RV) before every update (Algorithm 1)
    eval_every: int = 10          # greedy evaluation every k episodes (0: never)

    def __post_init__(self) -> None:
        _require(self.kind in ("online_sarsa", "gptd"), "kind", f"must be online_sarsa or gptd (got {self.kind!r})")
        _require(0 <= self.discount <= 1, "discount", f"must be in [0, 1] (got {self.discount})")
        _require(self.rule in ("sarsa", "q_learning"), "rule", f"must be sarsa or q_learning (got {self.rule!r})")
        _positive(self, "n_episodes", "steps_per_episode")
        _non_negative(self, "eval_every")


# --------------------------------------------------------------------------------------
# The top level
# --------------------------------------------------------------------------------------
@dataclass
class Config:
    """The composed config of one job (one arm of one figure for one seed)."""

    seed: int = 0
    profile: str = "paper"
    #: Re-run a job even if a FINISHED run with the same resolved config exists.
    force: bool = False
    #: The figure id (``fig-3.1``): the MLflow experiment's name.
    figure: Optional[str] = None
    caption: str = ""
    #: The module under ``experiments/`` that runs and reports this figure.
    module: Optional[str] = None
    #: The arm (the compared method) this job runs; sweeps go over ``arm=`` options.
    arm: Optional[str] = None
    #: For figures that analyse trained agents: the experiment whose runs they read.
    source: Optional[str] = None
    #: Settings of such analyses (a start state, an episode length, a grid size).
    start_state: Optional[List[float]] = None
    max_steps: Optional[int] = None
    grid: Optional[int] = None
    #: The reading of the dissertation's text this job runs under (conf/reading/<name>.yaml;
    #: ``primary`` is the one each figure's report argues for). A reading is a set of
    #: assignments ``reading_sets`` (key path → value) applied, by :func:`apply_reading`,
    #: to every job whose config matches ``reading_when`` (key path → value).
    reading: str = "primary"
    reading_when: Dict[str, Any] = field(default_factory=dict)
    reading_sets: Dict[str, Any] = field(default_factory=dict)
    #: A reading with a value per figure (the pilot protocol's ``pilot_tuned``): a list of
    #: ``{when: ..., sets: ...}`` cases, each applied as ``reading_when``/``reading_sets``
    #: are. None for every other reading. Left out of the job's hash and params
    #: (:func:`sbrl.tracking.job_config`): the settings a case applies are in the config.
    reading_cases: Optional[List[Dict[str, Any]]] = None
    #: Set by :func:`apply_reading`: the keys the reading changed (None: not applied yet).
    #: Bookkeeping, not part of the job's identity (left out of its hash and params).
    reading_changed: Optional[List[str]] = None
    #: A study's description (conf/study/<name>.yaml: its name, version, the parameter paths
    #: it sweeps, the claims it informs); None for the experiments' own jobs.
    study: Optional[Dict[str, Any]] = None
    #: Per-profile counts; ``scale`` is the selected profile's entry.
    scales: Dict[str, Any] = field(default_factory=dict)
    scale: Any = None
    data: Any = None
    env: Any = None
    fa: Any = None
    agent: Any = None
    exploration: Any = None
    evaluation: Any = None


#: How a schema's name ends (``rvm_schema``): an option file's base, not an option itself.
SCHEMA_SUFFIX = "_schema"


def register_configs() -> None:
    """Register every schema; the option YAMLs refer to them by name (``- rvm_schema``)."""
    cs = ConfigStore.instance()
    cs.store(name="base_config", node=Config)
    for name, node in {
        "rvm_schema": RVMConf,
        "frvm_schema": FixedBasisRVMConf,
        "orvm_schema": OnlineRVMConf,
        "morvm_schema": MultiOutputRVMConf,
        "nn_schema": MLPQNetworkConf,
        "gptd_schema": GPTDConf,
    }.items():
        cs.store(group="fa", name=name, node=node)
    cs.store(group="data", name="curve_schema", node=CurveDataConf)
    cs.store(group="env", name="env_schema", node=EnvConf)
    cs.store(group="exploration", name="epsilon_greedy_schema", node=EpsilonGreedyConf)
    cs.store(group="exploration", name="softmax_schema", node=SoftmaxConf)
    cs.store(group="agent", name="fitted_q_schema", node=FittedQConf)
    cs.store(group="agent", name="online_schema", node=OnlineAgentConf)
    cs.store(group="agent", name="frvm_rl_schema", node=FRVMRLConf)
    cs.store(group="practice", name="practice_schema", node=PracticeConf)
    cs.store(group="evaluation", name="evaluation_schema", node=EvaluationConf)
    cs.store(group="agent", name="svr_actor_critic_schema", node=SVRActorCriticConf)
    cs.store(group="agent", name="replay_rvm_schema", node=ReplayRVMRLConf)
    cs.store(group="agent", name="online_sarsa_schema", node=OnlineSARSAConf)
    cs.store(group="fa", name="orvm_rl", node=OnlineRVMRLConf)
    cs.store(group="fa", name="morvm_rl", node=MultiOutputRVMRLConf)


#: The groups whose values :func:`validate` checks through their dataclass.
VALIDATED_GROUPS = ("fa", "data", "env", "agent", "exploration", "evaluation")


_ABSENT = object()


def _plain(value: Any) -> Any:
    return OmegaConf.to_container(value, resolve=True) if isinstance(value, (DictConfig, ListConfig)) else value


def apply_reading(cfg: DictConfig) -> List[str]:
    """Apply the job's reading to its config, in place; returns the keys it changed.

    The reading applies when every ``reading_when`` key exists with that value (a reading of
    the RMSE filter leaves the arms without one alone); then each ``reading_sets`` key that
    exists in the job's config gets the reading's value (the guard of the online RVMs is not
    a key of GPTD's). A reading that changes nothing leaves the job as its primary run: the
    runner skips it (:func:`sbrl.app.run_job`) and the report takes the primary run instead.
    A reading with ``reading_cases`` applies each case's ``when``/``sets`` so, in order.
    The config records what was changed (``reading_changed``): applying again changes
    nothing more and returns the same keys."""
    if cfg.get("reading_changed") is not None:
        return list(cfg.reading_changed)
    cases = [(_plain(cfg.get("reading_when")) or {}, _plain(cfg.get("reading_sets")) or {})]
    cases += [(case.get("when") or {}, case.get("sets") or {}) for case in _plain(cfg.get("reading_cases")) or []]
    changed = []
    for when, sets in cases:
        changed += _apply_case(cfg, when, sets)
    if "reading_changed" in cfg:
        cfg.reading_changed = changed
    return changed


def _apply_case(cfg: DictConfig, when: Dict[str, Any], sets: Dict[str, Any]) -> List[str]:
    """One case of a reading (:func:`apply_reading`): its ``sets`` where every ``when`` holds."""
    changed = []
    if when == {} and sets == {}:
        return changed
    if all(_plain(OmegaConf.select(cfg, key, default=_ABSENT)) == wanted for key, wanted in when.items()):
        for key, value in sets.items():
            current = OmegaConf.select(cfg, key, default=_ABSENT)
            if current is _ABSENT or _plain(current) == value:
                continue
            OmegaConf.update(cfg, key, value, merge=False)
            changed.append(key)
    return changed


def validate(cfg: DictConfig) -> None:
    """Check what composition cannot: an experiment is chosen, the seed is one numpy's seed
    sequences and the store take (:data:`sbrl.seeding.MAX_SEED`), the profile exists, and each
    group's values are in range. Raises :class:`ConfigValueError` with a full key path."""
    if cfg.get("figure") is None or cfg.get("module") is None:
        raise ConfigValueError("experiment", "is missing: choose one with experiment=<name>")
    _require(0 <= cfg.seed <= MAX_SEED, "seed", f"must be an integer from 0 to {MAX_SEED} (got {cfg.seed})")
    _require(cfg.profile in PROFILES, "profile", f"must be one of {list(PROFILES)} (got {cfg.profile!r})")
    _require(cfg.profile in cfg.scales, "profile", f"{cfg.profile!r} has no scale in this experiment")
    _require(cfg.arm is not None, "arm", "is missing: the experiment must choose a default arm")
    for group in VALIDATED_GROUPS:
        node = cfg.get(group)
        if isinstance(node, DictConfig) and OmegaConf.get_type(node) not in (dict, None):
            try:
                OmegaConf.to_object(node)  # runs the dataclass's __post_init__ checks
            except ConfigValueError as err:
                raise ConfigValueError(f"{group}.{err.key}", err.message) from None
    _check_env_kwargs(cfg.get("env"))
    tasks = OmegaConf.select(cfg, "agent.transfer_tasks")
    if tasks:  # each single-goal task's env is built with that goal: check them as its goals
        task_env = OmegaConf.create(OmegaConf.to_container(cfg.env, resolve=True))
        task_env.kwargs = {**(task_env.get("kwargs") or {}), "goals": OmegaConf.to_container(tasks)}
        try:
            _check_env_kwargs(task_env)
        except ConfigValueError as err:
            raise ConfigValueError("agent.transfer_tasks", err.message) from None
    _check_study(cfg.get("study"), cfg)


def _check_study(study, cfg: DictConfig) -> None:
    """A study (conf/study/<name>.yaml) names itself, the config paths it sweeps (each a key
    of the composed config) and the claims it informs (each one of CATALOGUE.md's ids)."""
    if not study:
        return
    _require(bool(study.get("name")), "study.name", "is missing")
    parameters = list(study.get("parameters") or [])
    _require(0 < len(parameters) <= 2, "study.parameters", f"must name one or two config paths (got {parameters})")
    for path in parameters:
        _require(OmegaConf.select(cfg, str(path), default=_MISSING) is not _MISSING, "study.parameters",
                 f"{path!r} is not a key of the composed config")
    _require(bool(list(study.get("claims") or [])), "study.claims", "must name the claims the study informs")


_MISSING = object()


def _check_env_kwargs(env_cfg) -> None:
    """Values given in ``env.kwargs`` are checked by the env itself (e.g. an octopus goal
    outside the arm's workspace): build it once, so that a bad one is a one-line config error
    before any run is created. Envs without kwargs keep their (valid) defaults: not built."""
    if not isinstance(env_cfg, DictConfig) or not env_cfg.get("kwargs"):
        return
    from sbrl.agents.common import make_env

    try:
        make_env(env_cfg).close()
    except (ValueError, TypeError) as err:
        raise ConfigValueError("env.kwargs", f"rejected by {env_cfg.id}: {str(err).splitlines()[0]}") from None


# --------------------------------------------------------------------------------------
# Chapter 5's one-RVM RVM-RL over continuous actions (conf/agent/replay_rvm.yaml)
# --------------------------------------------------------------------------------------
#: The continuous-action searches of :mod:`sbrl.action_search` by config name.
SEARCHES = ("rv_sampling", "gradient", "rv_gradient")


@dataclass
class ReplayRVMRLConf:
    """:class:`sbrl.agents.replay_rvm.ReplayRVMAgent`: one FA trained after every batch on
    the batch plus the replayed snapshot memory (§5.2.1), greedy actions by ``search``
    (``rv_sampling``: eq. 5.2; ``gradient``: SCG on the FA's input gradient, §5.1;
    ``rv_gradient``: gradient search from every RV action, §5.4)."""

    kind: str = "replay_rvm"
    discount: float = 0.99
    n_episodes: int = 200
    max_episode_steps: Optional[int] = None  # None: the env's registered limit
    batch: Any = "episode"        # "episode" or a number of steps per fit
    search: str = "rv_sampling"   # SEARCHES
    search_start: str = "best_rv"  # gradient: best_rv (RV sampling's choice) | previous (the last action)
    search_iterations: int = 20   # SCG iterations per gradient search
    search_max_starts: Optional[int] = None  # rv_gradient: at most this many RV actions (None: all)
    filter: str = "accept_all"    # sbrl.heuristics.FILTERS
    filter_threshold: float = 1.0
    blend: str = "union"          # union (the one RVM, w <- (1 - c) w + c w_new) | replace (the network)
    blend_c: float = 0.6
    blend_discarded: str = "zero"
    transfer: str = "latest"      # the snapshot memory: latest | accumulated | none
    replay_as_initial_basis: bool = False
    warm_start: bool = False
    #: Transfer (fig-5.7): the goals of the single-goal tasks trained first, one agent each, whose
    #: final RVs and snapshot memories start this run (None: start empty), and their episodes.
    transfer_tasks: Optional[List[Any]] = None
    task_episodes: Optional[int] = None

    def __post_init__(self) -> None:
        from sbrl.heuristics import BLENDS, FILTERS, TRANSFERS

        _require(0 <= self.discount <= 1, "discount", f"must be in [0, 1] (got {self.discount})")
        _positive(self, "n_episodes", "search_iterations")
        _require(self.batch == "episode" or (isinstance(self.batch, int) and not isinstance(self.batch, bool)
                                             and self.batch >= 1),
                 "batch", f"must be 'episode' or a positive number of steps (got {self.batch!r})")
        _require(self.search in SEARCHES, "search", f"must be one of {', '.join(SEARCHES)} (got {self.search!r})")
        _require(self.search_start in ("best_rv", "previous"), "search_start",
                 f"must be best_rv or previous (got {self.search_start!r})")
        _require(self.max_episode_steps is None or self.max_episode_steps >= 1, "max_episode_steps",
                 f"must be >= 1 (got {self.max_episode_steps})")
        _require(self.search_max_starts is None or self.search_max_starts >= 1, "search_max_starts",
                 f"must be >= 1 (got {self.search_max_starts})")
        _require(0 < self.blend_c <= 1, "blend_c", f"must be in (0, 1] (got {self.blend_c})")
        _positive(self, "filter_threshold")
        _require(self.task_episodes is None or self.task_episodes >= 1, "task_episodes",
                 f"must be >= 1 (got {self.task_episodes})")
        if self.transfer_tasks is not None:
            tasks = list(self.transfer_tasks)
            _require(len(tasks) >= 1 and all(len(list(g)) == 2 for g in tasks), "transfer_tasks",
                     f"must be a non-empty list of (x, y) goals (got {tasks!r})")
            _require(self.blend == "union", "transfer_tasks", "needs blend union (the one RVM's RVs are transferred)")
        for key, table in (("filter", FILTERS), ("blend", BLENDS), ("transfer", TRANSFERS),
                           ("blend_discarded", ("fade", "zero"))):
            value = getattr(self, key)
            _require(value in table, key, f"must be one of {sorted(table)} (got {value!r})")


# --------------------------------------------------------------------------------------
# The actor-critic online-SVR agent (Table 4.1; conf/agent/svr_actor_critic.yaml)
# --------------------------------------------------------------------------------------
@dataclass
class SVRParamsConf:
    """One accurate online SVR (:class:`sbrl.fa.svr.OnlineSVR`): box constraint C, tube
    width ε, RBF γ_k on inputs standardised by the env's bounds (:mod:`sbrl.kernels`).
    Checked by the agent's schema."""

    C: float = 1.0
    epsilon: float = 0.1
    gamma: float = 1.0


@dataclass
class SVRActorCriticConf:
    """:mod:`sbrl.agents.svr_actor_critic`: online-SVR critic V(s) and actor p(s, a)."""

    kind: str = "svr_actor_critic"
    discount: float = 0.99
    n_minibatches: int = 200
    samples_per_minibatch: int = 1000
    actor_step: float = 0.5   # β of p(s, a) <- p(s, a) + β δ
    max_samples: int = 300    # training-set window of each SVR (oldest forgotten first)
    critic: SVRParamsConf = field(default_factory=SVRParamsConf)
    actor: SVRParamsConf = field(default_factory=SVRParamsConf)

    def __post_init__(self) -> None:
        _require(0 <= self.discount <= 1, "discount", f"must be in [0, 1] (got {self.discount})")
        _positive(self, "n_minibatches", "samples_per_minibatch", "actor_step", "max_samples")
        for name in ("critic", "actor"):
            svr = getattr(self, name)
            _require(svr.C > 0, f"{name}.C", f"must be > 0 (got {svr.C})")
            _require(svr.epsilon >= 0, f"{name}.epsilon", f"must be >= 0 (got {svr.epsilon})")
            _require(svr.gamma > 0, f"{name}.gamma", f"must be > 0 (got {svr.gamma})")
