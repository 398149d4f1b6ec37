"""The Hydra entry point: ``python -m sbrl experiment=<name> [overrides]``.

One invocation runs one job (one arm of one figure for one seed); ``-m`` sweeps — by
default over the experiment's own ``hydra.sweeper.params`` (its arms × seeds). Each job:

1. composes and validates its config (:mod:`sbrl.config`),
2. opens its MLflow run (:class:`sbrl.tracking.JobRun`) — or skips if the same config
   already FINISHED,
3. calls ``run(cfg, run)`` of the experiment's module under ``experiments/``, which trains
   and logs metrics and snapshots. Training never plots; ``python -m sbrl.report`` does.

Before Hydra launches anything, :func:`preflight` composes every job of the command line
and validates it, so a typo, a wrong type, an out-of-range value or an arm of another
experiment is reported on one line (naming the key) with exit status 2, and no run is
created. ``--help`` prints sbrl's own page, read from the config tree (:func:`help_text`);
``--hydra-help`` is Hydra's.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import re
import sys
import textwrap
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Sequence

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from sbrl import REPO_ROOT, require_checkout
from sbrl.config import PRIMARY, SCHEMA_SUFFIX, ConfigValueError, apply_reading, register_configs, validate
from sbrl.tracking import causes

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
def run_job(cfg: DictConfig, overrides: Sequence[str] = (), hydra_job: bool = False) -> Optional[str]:
    """Run one composed job; returns its MLflow run id (None if it was skipped).

    ``hydra_job``: Hydra launched it, and its config tells the job's number and sweep. A job
    its sweep's parent found FINISHED is skipped before its experiment module is imported
    or the store is opened. One terminal line when it starts, ends or is skipped
    (:mod:`sbrl.progress`)."""
    from sbrl.progress import Job
    from sbrl.tracking import Interrupted, JobRun, signal_received

    changed = job_reading_changes(cfg)
    job = Job.from_hydra(cfg, overrides) if hydra_job else Job(cfg, overrides)
    if cfg.reading != PRIMARY and not changed:
        job.skipped(f"reading {cfg.reading} does not change this arm (its primary run stands for it)")
        return None
    if job.finished_before():
        job.skipped()
        return None
    module = importlib.import_module(str(cfg.module))
    run = JobRun(cfg, overrides, sweep=job.sweep_id, label=job.label)
    try:
        with run:
            if run.skipped:
                job.skipped()
                return None
            job.started()
            log.debug("%s: run %s", job.label, run.run_id)
            module.run(cfg, run)
    except BaseException as err:
        job.ended(run, err)
        if run.status == "KILLED" and not isinstance(err, KeyboardInterrupt):
            # an interrupt that reached the job as another exception (numba's SystemError,
            # an error caused by an interrupt it swallowed) ends the command as an interrupt
            raise Interrupted(f"signal {signal_received()}") from err
        raise
    job.ended(run)
    return run.run_id


def _task(cfg: DictConfig) -> None:
    """One job, as Hydra launches it (in this process or in a worker)."""
    run_job(cfg, list(HydraConfig.get().overrides.task), hydra_job=True)


def _hydra_main() -> None:
    """Hand ``sys.argv`` to Hydra (:func:`main` calls it after :func:`preflight`). An
    interrupted job or sweep ends with one line per job it marked KILLED and how to resume,
    exit status 128 + the signal, not a traceback; so does a sweep whose joblib worker was
    killed outright (the out-of-memory killer), with exit status 1 (:mod:`sbrl.progress`)."""
    from contextlib import nullcontext
    from unittest import mock

    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    from sbrl.progress import WorkerLost, close_left_running, lost_workers_reported, report_interrupt, report_lost_worker

    _, multirun, skip = _split_cli(sys.argv[1:])
    # Preflight composed and validated every job of this sweep; Hydra's sweeper would compose
    # each once more before launching it (a third of the time a re-run of a finished sweep
    # takes: its jobs are skipped at once).
    once = (mock.patch.object(BasicSweeper, "validate_batch_is_legal", lambda self, batch: None)
            if multirun and not skip else nullcontext())
    try:
        with once, lost_workers_reported() if multirun else nullcontext():
            hydra.main(config_path=str(CONF_DIR), config_name="config", version_base="1.3")(_task)()
    except KeyboardInterrupt as err:
        sys.exit(report_interrupt(err))
    except WorkerLost as err:
        sys.exit(report_lost_worker(err))
    except BaseException:  # a sweep stopped by an error: joblib killed its other workers
        close_left_running()
        raise


# --------------------------------------------------------------------------------------
# Preflight: compose and validate every job before anything runs
# --------------------------------------------------------------------------------------
_HYDRA_NOISE = ("Set the environment variable", "To append to your config", "object_type=", "full_key:",
                "Config search path", "provider=")


#: How OmegaConf names a type it could not convert a value to, and how sbrl says it.
_EXPECTED_TYPES = {"Integer": "an integer", "Float": "a number", "bool": "true or false"}


def _wrong_type(err: BaseException) -> Optional[str]:
    """``seed must be an integer (got 'abc')``: a value OmegaConf could not convert to its
    key's type (its ValidationError carries the key and the value); None for other errors."""
    from omegaconf.errors import ValidationError

    for cause in causes(err):
        if isinstance(cause, ValidationError) and cause.full_key:
            message = str(cause.msg).splitlines()[0]
            converted = re.search(r"converted to (\w+)|not a valid (bool)", message)
            expected = _EXPECTED_TYPES.get(converted.group(1) or converted.group(2)) if converted else None
            if expected:
                return f"{cause.full_key} must be {expected} (got {cause.value!r})"
            return f"{cause.full_key} has the wrong type (got {cause.value!r}): {message}"
    return None


def one_line(err: BaseException) -> str:
    """Hydra's and OmegaConf's multi-line messages (and their causes) as one line."""
    from hydra.errors import OverrideParseException

    if isinstance(err, OverrideParseException):
        return f"cannot parse {err.override!r}: {err.message.splitlines()[0]}"
    wrong_type = _wrong_type(err)
    if wrong_type:
        return wrong_type
    parts: List[str] = []
    for cause in causes(err):
        text = str(cause)
        options = re.search(r"Available options in '([^']+)':(.*?)(Config search path|$)", text, re.S)
        if options:
            # the group's options as a person chooses them: not the schemas the option files name
            names = ", ".join(name for name in (line.strip() for line in options.group(2).splitlines())
                              if name and not name.endswith(SCHEMA_SUFFIX))
            text = text[: options.start()] + f"(available {options.group(1)} options: {names})"
        for line in text.splitlines():
            line = line.strip()
            if line and "$VALUE" not in line and not line.startswith(_HYDRA_NOISE) and line not in parts:
                parts.append(line)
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


def compose_job(overrides: Sequence[str], return_hydra_config: bool = False,
                changes: Optional[List[str]] = None) -> DictConfig:
    """Compose one job's config exactly as ``python -m sbrl`` would (its reading applied,
    :func:`sbrl.config.apply_reading`), and validate it. ``changes``: a list that receives
    the keys the reading changed."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    chosen = _choices(overrides)
    check_arm(chosen.get("experiment"), chosen.get("arm"))
    check_reading(chosen.get("experiment"), chosen.get("reading"))
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            cfg = compose("config", overrides=list(overrides), return_hydra_config=return_hydra_config)
    except Exception as err:
        raise ConfigError(one_line(err)) from None
    finally:
        GlobalHydra.instance().clear()
    try:
        changed = job_reading_changes(cfg)
        if changes is not None:
            changes.extend(changed)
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
    # The command line's own jobs first: a bad value there is found before any expansion.
    composed = [(job, compose_job(job, return_hydra_config=True)) for job in cli_jobs]
    n_jobs = 0
    for job, cfg in composed:
        # The experiment's own sweep (arms × seeds) joins the command line's, which wins.
        given = {o.split("=", 1)[0].lstrip("+~") for o in job}
        params = cfg.hydra.sweeper.get("params") or {}
        extra = [f"{k}={v}" for k, v in params.items() if k not in given]
        for sweep_job in _expand(extra) if extra else [[]]:
            compose_job(list(job) + sweep_job)
            n_jobs += 1
    return n_jobs


# --------------------------------------------------------------------------------------
# The config tree: experiments and their arms
# --------------------------------------------------------------------------------------
def _natural(name: str) -> list:
    """Sort key that puts l2 before l10 and n21 before n101."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name)]


def experiment_names() -> List[str]:
    """The experiments: one per file conf/experiment/<name>.yaml."""
    return sorted((path.stem for path in (CONF_DIR / "experiment").glob("*.yaml")), key=_natural)


def experiment_figures() -> Dict[str, str]:
    """experiment → its figure id (``fig_3_1`` → ``fig-3.1``): the ``figure`` of
    conf/experiment/<name>.yaml, the MLflow experiment's name and the report's."""
    return {name: str(OmegaConf.load(CONF_DIR / "experiment" / f"{name}.yaml").figure) for name in experiment_names()}


def experiment_named(spelling: str) -> str:
    """The experiment ``spelling`` names: an experiment's name (``fig_3_1``) or its figure id
    (``fig-3.1``); anything else unchanged (composing reports it)."""
    by_figure = {figure: name for name, figure in experiment_figures().items()}
    return by_figure.get(spelling, spelling)


def _experiments_by_name(args: Sequence[str]) -> List[str]:
    """The command line with each ``experiment=`` value (or comma list of them) spelled as
    the experiment's name: ``experiment=fig-3.1`` -> ``experiment=fig_3_1``."""
    out = []
    for arg in args:
        key, is_set, value = arg.partition("=")
        if is_set and key.lstrip("+") == "experiment" and not arg.startswith("-"):
            arg = f"{key}={','.join(experiment_named(v) for v in value.split(','))}"
        out.append(arg)
    return out


def arms_of(experiment: str) -> List[str]:
    """An experiment's arms as ``arm=`` values: one per file conf/arm/<experiment>/<arm>.yaml."""
    return sorted((f"{experiment}/{path.stem}" for path in (CONF_DIR / "arm" / experiment).glob("*.yaml")),
                  key=_natural)


def default_arm(experiment: str) -> Optional[str]:
    """The arm an experiment runs without ``arm=``: its defaults list's ``override /arm: ...``."""
    spec = OmegaConf.load(CONF_DIR / "experiment" / f"{experiment}.yaml")
    for entry in spec.get("defaults") or []:
        if isinstance(entry, DictConfig):
            for key, value in entry.items():
                if key.split()[-1].strip("/") == "arm":
                    return str(value)
    return None


def check_arm(experiment: Optional[str], arm: Optional[str]) -> None:
    """An experiment runs only its own arms, the files under conf/arm/<experiment>/. Any other
    ``arm=`` (a typo, or another figure's arm, which would run that figure's method in this
    figure's code) is a :class:`ConfigError` that lists the experiment's arms."""
    if experiment is None or arm is None or experiment not in experiment_names():
        return  # no experiment, or an unknown one: composing reports it
    own = arms_of(experiment)
    if arm in own:
        return
    listing = f"{experiment}'s arms are {', '.join(own)}"
    if "/" in arm and (CONF_DIR / "arm" / f"{arm}.yaml").is_file():
        owner = arm.rsplit("/", 1)[0]
        raise ConfigError(f"arm {arm!r} belongs to {owner}, not {experiment}: {listing}")
    raise ConfigError(f"arm {arm!r} does not exist: {listing}")


def check_reading(experiment: Optional[str], reading: Optional[str]) -> None:
    """An experiment runs the readings its sweep names (:func:`readings_of`): any other
    ``reading=`` (one written for another figure, which would change nothing here and be
    skipped) is a :class:`ConfigError` that lists the experiment's readings. A reading of
    the experiment that leaves a given arm unchanged is still skipped when it runs."""
    if experiment is None or reading is None or experiment not in experiment_names():
        return  # no experiment, or an unknown one: composing reports it
    own = readings_of(experiment)
    if reading not in own:
        raise ConfigError(f"reading {reading!r} is not a reading of {experiment}: its readings are {', '.join(own)}")


def readings_of(experiment: str) -> List[str]:
    """The readings an experiment's sweep runs (its ``hydra.sweeper.params.reading``),
    primary first; ``[primary]`` if it names none."""
    spec = OmegaConf.load(CONF_DIR / "experiment" / f"{experiment}.yaml")
    listed = OmegaConf.select(spec, "hydra.sweeper.params.reading", default=None)
    names = [r.strip() for r in str(listed).split(",")] if listed else []
    return [PRIMARY] + [r for r in names if r and r != PRIMARY]


def reading_changes(experiment: str, arm: str, reading: str, profile: str = "paper") -> List[str]:
    """The config keys that ``reading`` changes in the experiment's ``arm`` (arm name without
    the experiment prefix); [] when it leaves the arm as in the primary reading."""
    changes: List[str] = []
    compose_job([f"experiment={experiment}", f"arm={experiment}/{arm}", f"reading={reading}",
                 f"profile={profile}"], changes=changes)
    return changes


def job_reading_changes(cfg: DictConfig) -> List[str]:
    """Apply the job's reading (:func:`sbrl.config.apply_reading`); returns what it changed,
    which the config records (``reading_changed``).

    A figure with a ``source`` (fig-4.8 draws fig-4.3's trained agents) trains nothing: a
    reading changes its job through the agent it reads, the source's job of the same arm,
    reading and profile. When the reading changes nothing in the job itself, its changes to
    that source job count, as ``source:<key>`` (``source:fa.gamma``); the job then reads
    the source's run of that reading (:func:`sbrl.report.selection.source_run`)."""
    changed = apply_reading(cfg)
    if changed or not cfg.get("source") or cfg.reading == PRIMARY:
        return changed
    source = experiment_named(str(cfg.source))
    if cfg.reading not in readings_of(source):
        return changed
    try:
        changed = [f"source:{key}" for key in reading_changes(source, str(cfg.arm), str(cfg.reading), str(cfg.profile))]
    except ConfigError:  # the source has no such arm: the reading cannot reach this job
        return changed
    if "reading_changed" in cfg:
        cfg.reading_changed = changed
    return changed


def reading_text(reading: str) -> str:
    """The reading's description: the comment at the top of conf/reading/<reading>.yaml."""
    return _comment(CONF_DIR / "reading" / f"{reading}.yaml")


def _choices(overrides: Sequence[str]) -> Dict[str, str]:
    """The values one job's overrides set, by key or group (``experiment=fig_3_1`` ->
    ``{"experiment": "fig_3_1"}``); deletions and non-string values are left out."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:
        parsed = OverridesParser.create().parse_overrides(list(overrides))
    except Exception as err:
        raise ConfigError(one_line(err)) from None
    return {o.key_or_group: o.value() for o in parsed if not o.is_delete() and isinstance(o.value(), str)}


# --------------------------------------------------------------------------------------
# --help: sbrl's own page, read from the config tree
# --------------------------------------------------------------------------------------
HELP_FLAGS = ("--help", "-h")
_WIDTH = 88
_INDENT = " " * 17  # where an entry's text starts, after its name

#: What the profiles mean (the names are :data:`sbrl.config.PROFILES`).
_PROFILE_NOTES = {"paper": "the dissertation's scale", "smoke": "tiny counts, the same code path (tests, CI)"}

#: What the launchers do. The names come from Hydra (conf/hydra/launcher/ and the installed
#: launcher plugins); one without a note here shows the first comment of its config file.
_LAUNCHER_NOTES = {
    "basic": "one job after another, in this process",
    "joblib": "parallel processes on this machine: hydra.launcher.n_jobs=N",
    "joblib_local": "joblib on every core",
    "slurm": "SLURM jobs through submitit with sbrl's resources: hydra.launcher.partition=P",
    "submitit_local": "submitit processes on this machine",
    "submitit_slurm": "submitit's own SLURM defaults (prefer slurm)",
}

_OPTIONS = [
    ("seed=N", "the job's seed; every random number derives from it (default {seed})"),
    ("force=true", "re-run a job even if its run with the same config already FINISHED"),
    ("KEY=VALUE", "change any value of the composed config, e.g. fa.gamma=0.2"),
    ("-m", "sweep: comma lists and range(a,b) expand; the experiment's own sweep (arms x "
           "seeds) fills in every key the command line does not set"),
    ("--cfg job", "print the composed config instead of running it"),
    ("--hydra-help", "Hydra's own help (--info, --config-dir, --cfg hydra, ...)"),
]

_EXAMPLES = [
    ("python -m sbrl experiment=fig_3_1 profile=smoke", "one quick job, the default arm"),
    ("python -m sbrl experiment=fig_3_1 arm=fig_3_1/orvm seed=3 fa.gamma=0.2", "change one part"),
    ("python -m sbrl -m experiment=fig_4_3 hydra/launcher=joblib_local", "the figure's sweep, all cores"),
    ("python -m sbrl -m experiment=fig_3_1 arm=fig_3_1/borvm fa.buffer_size=5,10,25", "a sweep of your own"),
    ("python -m sbrl experiment=fig_4_3 --help", "an experiment's arms and sweep"),
    ("python -m sbrl -m study=fig_6_2_gamma hydra/launcher=joblib_local", "a study (then render its figure)"),
    ("python -m sbrl.report fig-3.1", "render a figure's report from MLflow"),
]


def _summary(text: str) -> str:
    """The first clause of a caption or comment, without a ``Figure 3.1:`` label: up to the
    first '. ' (before a capital or a digit) or '; ' outside parentheses."""
    text = re.sub(r"^(Figure|Table) [\d.]+:\s*", "", " ".join(text.split()))
    depth = 0  # of parentheses: "(our choice; ...)" or "(ref. [62])" ends nothing
    for i, char in enumerate(text):
        depth += (char == "(") - (char == ")")
        rest = text[i + 1:]
        if depth == 0 and (char == ";" and rest.startswith(" ") or char == "." and re.match(r" [A-Z0-9]|$", rest)):
            return text[:i]
    return text


def _comment(path: Path) -> str:
    """A config file's leading comment as one paragraph (without Hydra's ``@package`` line)."""
    lines = []
    for line in path.read_text().splitlines():
        if not line.startswith("#"):
            break
        text = line.lstrip("#").strip()
        if not text.startswith("@package"):
            lines.append(text)
    return " ".join(lines)


def _wrap(text: str, first: str = _INDENT, rest: str = _INDENT) -> str:
    """``text`` filled to the page width, never breaking inside ``l = 10``."""
    glued = re.sub(r"(?<=\S) ([=<>]|->) (?=\S)", "\xa0\\1\xa0", text)  # textwrap breaks at ASCII spaces only
    filled = textwrap.fill(glued, _WIDTH, initial_indent=first, subsequent_indent=rest, break_on_hyphens=False)
    return filled.replace("\xa0", " ")


def _entry(name: str, text: str) -> str:
    """``  name           text``, wrapped at the page width with the text's lines aligned (a
    name too long for its column gets a line of its own)."""
    column = len(_INDENT) - 2
    if len(name) < column:
        return _wrap(text, first=f"  {name:<{column}}")
    return f"  {name}\n" + _wrap(text)


def _hydra_view():
    """The root config (with Hydra's node) and the launchers Hydra finds: sbrl's
    conf/hydra/launcher/ and those of the installed plugins."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            root = compose("config", return_hydra_config=True)
            launchers = GlobalHydra.instance().config_loader().get_group_options("hydra/launcher")
    finally:
        GlobalHydra.instance().clear()
    return root, launchers


def general_help() -> str:
    """``python -m sbrl --help``: usage, experiments and their arms, profiles, launchers,
    options and examples, all names read from the config tree (and Hydra's plugins)."""
    from sbrl.config import PROFILES

    root, launchers = _hydra_view()
    out = [
        "usage: python -m sbrl experiment=NAME [arm=NAME/ARM] [seed=N] [profile=NAME] [KEY=VALUE ...]",
        "       python -m sbrl -m experiment=NAME [KEY=V1,V2 ...]",
        "       python -m sbrl experiment=NAME --help",
        "",
        "Runs one job (one arm of one experiment for one seed); -m sweeps, by default over the",
        "experiment's arms and seeds. Every job is an MLflow run (MLFLOW_TRACKING_URI, default",
        "mlflow.db in the repository); a job whose run with the same config FINISHED is skipped.",
        "",
        "experiments (experiment=NAME; arm=NAME/ARM picks an arm, * marks the default):",
    ]
    for name in experiment_names():
        spec = OmegaConf.load(CONF_DIR / "experiment" / f"{name}.yaml")
        out.append(_entry(name, _summary(str(spec.get("caption") or spec.get("figure") or ""))))
        default = default_arm(name)
        arms = [arm.split("/")[-1] + ("*" if arm == default else "") for arm in arms_of(name)]
        out.append(_wrap("arms: " + "  ".join(arms), rest=_INDENT + "      "))
    studies = sorted((CONF_DIR / "study").glob("*.yaml"))
    if studies:
        out += ["", "studies (-m study=NAME: an experiment's sweep over a setting the text leaves open, on pilot",
                "seeds; its figure's report shows it under Studies; conf/study/):"]
        out += [_entry(path.stem, _summary(_comment(path))) for path in studies]
    out += ["", "profiles (profile=NAME):"]
    out += [_entry(p, _PROFILE_NOTES.get(p, "") + (" (default)" if p == root.profile else "")) for p in PROFILES]
    out += ["", "launchers (with -m: hydra/launcher=NAME):"]
    chosen = root.hydra.runtime.choices.get("hydra/launcher")
    for name in launchers:
        path = CONF_DIR / "hydra" / "launcher" / f"{name}.yaml"
        note = _LAUNCHER_NOTES.get(name) or (_summary(_comment(path)) if path.is_file() else "")
        out.append(_entry(name, note + (" (default)" if name == chosen else "")))
    out += ["", "options:"]
    out += [_entry(flag, text.format(seed=root.seed)) for flag, text in _OPTIONS]
    out += ["", "examples:"]
    for command, note in _EXAMPLES:
        out += [f"  # {note}", f"  {command}"]
    return "\n".join(out)


def experiment_help(overrides: Sequence[str]) -> str:
    """``python -m sbrl experiment=NAME --help``: the experiment's caption, its arms (each
    with the first clause of its config's comment) and its sweep at the chosen profile."""
    cfg = compose_job(overrides, return_hydra_config=True)
    name = str(cfg.hydra.runtime.choices.experiment)
    default = default_arm(name)
    out = [
        f"usage: python -m sbrl experiment={name} [arm={name}/ARM] [seed=N] [profile=NAME] [KEY=VALUE ...]",
        f"       python -m sbrl -m experiment={name} [KEY=V1,V2 ...]",
        "",
        _wrap(f"{cfg.figure} ({cfg.module}): {cfg.caption}", first="", rest="  "),
    ]
    if cfg.get("source"):
        out.append(f"  It trains nothing: it analyses the final agents of the runs of {cfg.source}.")
    out += ["", f"arms (arm={name}/ARM; * marks the default):"]
    for arm in arms_of(name):
        label = arm.split("/")[-1] + ("*" if arm == default else "")
        out.append(_entry(label, _summary(_comment(CONF_DIR / "arm" / f"{arm}.yaml"))))
    out += ["", "readings (reading=NAME; the text's ambiguous sentences, conf/reading/; the sweep runs these):"]
    for reading in readings_of(name):
        out.append(_entry(reading, _summary(reading_text(reading))))
    params = cfg.hydra.sweeper.get("params") or {}
    sweep = [f"{key}={value}" for key, value in params.items()]
    n_jobs = len(_expand(sweep)) if sweep else 1
    out += ["", f"sweep (-m; profile={cfg.profile}: {n_jobs} jobs; a key set on the command line replaces it):"]
    out += [f"  {item}" for item in sweep]
    out += ["", f"python -m sbrl experiment={name} --cfg job   prints the composed config."]
    return "\n".join(out)


def help_text(args: Sequence[str]) -> str:
    """The ``--help`` page for a command line: an experiment's own page if it names one."""
    overrides = [arg for arg in args if "=" in arg and not arg.startswith("-")]  # not --cfg's "job"
    if "experiment" in _choices(overrides):
        return experiment_help(overrides)
    return general_help()


def main(argv: Optional[Iterable[str]] = None) -> None:
    """``python -m sbrl``: sbrl's help, or preflight and then hand the command line to Hydra
    (from a checkout only: :func:`sbrl.require_checkout`)."""
    require_checkout("sbrl")
    args = _experiments_by_name(sys.argv[1:] if argv is None else argv)
    try:
        if any(arg in HELP_FLAGS for arg in args):
            print(help_text(args))
            return
        preflight(args)
    except ConfigError as err:
        print(f"sbrl: error: {err}", file=sys.stderr)
        sys.exit(2)
    sys.argv = [sys.argv[0]] + args
    _hydra_main()
