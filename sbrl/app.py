"""The Hydra entry point: ``python -m sbrl experiment=<name> [overrides]``.

One invocation runs one job (one arm of one figure for one seed); ``-m`` sweeps — by
default over the experiment's own ``hydra.sweeper.params`` (its arms × seeds). Each job:

1. composes and validates its config (:mod:`sbrl.config`),
2. opens its MLflow run (:class:`sbrl.tracking.JobRun`) — or skips if the same config
   already FINISHED,
3. calls ``run(cfg, run)`` of the experiment's module under ``experiments/``, which trains
   and logs metrics and snapshots. Training never plots; ``python -m sbrl.report`` does.

Before Hydra launches anything, :func:`preflight` composes every job of the command line
and validates it, so a typo, a wrong type or an out-of-range value is reported on one line
(naming the key) with exit status 2, and no run is created.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import re
import sys
from typing import Iterable, List, Optional, Sequence

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from sbrl import REPO_ROOT
from sbrl.config import ConfigValueError, register_configs, validate

CONF_DIR = REPO_ROOT / "conf"
log = logging.getLogger("sbrl")

register_configs()
if not OmegaConf.has_resolver("sbrl_root"):
    OmegaConf.register_new_resolver("sbrl_root", lambda: str(REPO_ROOT))


class ConfigError(Exception):
    """A config that cannot run; its message is one line."""


# --------------------------------------------------------------------------------------
# The job
# --------------------------------------------------------------------------------------
def run_job(cfg: DictConfig, overrides: Sequence[str] = ()) -> Optional[str]:
    """Run one composed job; returns its MLflow run id (None if it was skipped)."""
    from sbrl.tracking import JobRun

    module = importlib.import_module(str(cfg.module))
    with JobRun(cfg, overrides) as run:
        if run.skipped:
            return None
        log.info("%s arm=%s seed=%d profile=%s: run %s", cfg.figure, cfg.arm, cfg.seed, cfg.profile, run.run_id)
        module.run(cfg, run)
        return run.run_id


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base="1.3")
def _hydra_main(cfg: DictConfig) -> None:
    overrides = list(HydraConfig.get().overrides.task)
    run_job(cfg, overrides)


# --------------------------------------------------------------------------------------
# Preflight: compose and validate every job before anything runs
# --------------------------------------------------------------------------------------
_HYDRA_NOISE = ("Set the environment variable", "To append to your config", "object_type=", "full_key:",
                "Config search path", "provider=")


def one_line(err: BaseException) -> str:
    """Hydra's and OmegaConf's multi-line messages (and their causes) as one line."""
    parts: List[str] = []
    seen = set()
    while err is not None and id(err) not in seen:
        seen.add(id(err))
        text = str(err)
        options = re.search(r"Available options in '([^']+)':(.*?)(Config search path|$)", text, re.S)
        if options:
            names = ", ".join(line.strip() for line in options.group(2).splitlines() if line.strip())
            text = text[: options.start()] + f"(available {options.group(1)} options: {names})"
        for line in text.splitlines():
            line = line.strip()
            if line and "$VALUE" not in line and not line.startswith(_HYDRA_NOISE) and line not in parts:
                parts.append(line)
        err = err.__cause__ or err.__context__
    return " ".join(parts[:3])


def _split_cli(argv: Sequence[str]):
    """(overrides, multirun?, skip_preflight?) from Hydra's command line."""
    overrides, multirun, skip = [], False, False
    for arg in argv:
        if arg in ("-m", "--multirun"):
            multirun = True
        elif arg.startswith("-"):
            # --help, --cfg job, --info, --config-dir ...: leave the whole command to Hydra
            skip = True
        else:
            overrides.append(arg)
    return overrides, multirun, skip


def _expand(overrides: Sequence[str]) -> List[List[str]]:
    """Every job of a sweep, as lists of plain ``key=value`` overrides."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parsed = OverridesParser.create().parse_overrides(list(overrides))
    batches = BasicSweeper.split_arguments(parsed, max_batch_size=None)
    return [list(job) for batch in batches for job in batch]


def compose_job(overrides: Sequence[str], return_hydra_config: bool = False) -> DictConfig:
    """Compose one job's config exactly as ``python -m sbrl`` would, and validate it."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            cfg = compose("config", overrides=list(overrides), return_hydra_config=return_hydra_config)
    except Exception as err:
        raise ConfigError(one_line(err)) from None
    finally:
        GlobalHydra.instance().clear()
    try:
        validate(cfg)
        if importlib.util.find_spec(str(cfg.module)) is None:
            raise ConfigValueError("module", f"{cfg.module!r} cannot be imported")
    except ConfigValueError as err:
        raise ConfigError(str(err)) from None
    except Exception as err:
        raise ConfigError(one_line(err)) from None
    return cfg


def preflight(argv: Sequence[str]) -> int:
    """Compose and validate every job the command line would launch; returns their count."""
    overrides, multirun, skip = _split_cli(argv)
    if skip:
        return 0
    if not multirun:
        compose_job(overrides)
        return 1
    try:
        cli_jobs = _expand(overrides)
    except Exception as err:
        raise ConfigError(one_line(err)) from None
    n_jobs = 0
    for job in cli_jobs:
        cfg = compose_job(job, return_hydra_config=True)
        # The experiment's own sweep (arms × seeds) joins the command line's, which wins.
        given = {o.split("=", 1)[0].lstrip("+~") for o in job}
        params = cfg.hydra.sweeper.get("params") or {}
        extra = [f"{k}={v}" for k, v in params.items() if k not in given]
        for sweep_job in _expand(extra) if extra else [[]]:
            compose_job(list(job) + sweep_job)
            n_jobs += 1
    return n_jobs


def main(argv: Optional[Iterable[str]] = None) -> None:
    """``python -m sbrl``: preflight, then hand the command line to Hydra."""
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        preflight(args)
    except ConfigError as err:
        print(f"sbrl: error: {err}", file=sys.stderr)
        sys.exit(2)
    sys.argv = [sys.argv[0]] + args
    _hydra_main()
