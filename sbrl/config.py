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
from omegaconf import MISSING, DictConfig, OmegaConf

#: The profiles: ``paper`` is the dissertation's scale, ``smoke`` shrinks the counts only.
PROFILES = ("paper", "smoke")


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
class RVMConf(KernelFields):
    """:class:`sbrl.fa.RVM`, the fast sequential RVM (Tipping & Faul 2003)."""

    _target_: str = "sbrl.fa.RVM"
    bias: bool = False
    max_iter: int = 100
    tol: float = 1e-5

    def __post_init__(self) -> None:
        super().__post_init__()
        _positive(self, "max_iter", "tol")


@dataclass
class FixedBasisRVMConf(RVMConf):
    """:class:`sbrl.fa.FixedBasisRVM` (fRVM, section 6.2.1); ``basis`` is (k, d) inputs."""

    _target_: str = "sbrl.fa.FixedBasisRVM"
    basis: Optional[List[List[float]]] = None


@dataclass
class OnlineRVMConf(RVMConf):
    """:class:`sbrl.fa.OnlineRVM`: oRVM with ``buffer_size=0``, boRVM with ``l > 0``."""

    _target_: str = "sbrl.fa.OnlineRVM"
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
    #: Per-profile counts; ``scale`` is the selected profile's entry.
    scales: Dict[str, Any] = field(default_factory=dict)
    scale: Any = None
    data: Any = None
    env: Any = None
    fa: Any = None
    agent: Any = None
    exploration: Any = None
    evaluation: Any = None


def register_configs() -> None:
    """Register every schema; the option YAMLs refer to them by name."""
    cs = ConfigStore.instance()
    cs.store(name="base_config", node=Config)
    for name, node in {
        "rvm_schema": RVMConf,
        "frvm_schema": FixedBasisRVMConf,
        "orvm_schema": OnlineRVMConf,
        "morvm_schema": MultiOutputRVMConf,
    }.items():
        cs.store(group="fa", name=name, node=node)
    cs.store(group="data", name="curve_schema", node=CurveDataConf)
    cs.store(group="env", name="env_schema", node=EnvConf)


#: The groups whose values :func:`validate` checks through their dataclass.
VALIDATED_GROUPS = ("fa", "data", "env", "agent", "exploration", "evaluation")


def validate(cfg: DictConfig) -> None:
    """Check what composition cannot: an experiment is chosen, the profile exists, and each
    group's values are in range. Raises :class:`ConfigValueError` with a full key path."""
    if cfg.get("figure") is None or cfg.get("module") is None:
        raise ConfigValueError("experiment", "is missing: choose one with experiment=<name>")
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
