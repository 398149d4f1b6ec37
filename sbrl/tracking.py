"""MLflow glue: one MLflow experiment per figure, one run per job (arm × seed).

Storage: the embedded SQLite store ``sqlite:///<repo>/mlflow.db`` with artifacts in
``<repo>/mlartifacts/`` unless ``MLFLOW_TRACKING_URI`` points elsewhere (a server, another
database). Everything here goes through :class:`mlflow.tracking.MlflowClient` with explicit
run ids — no global "active run" — so the same code runs in the main process, in joblib
workers and in SLURM jobs.

Reliability rules (they are tested):
- Parallel jobs share one SQLite file. The experiment is created before any job starts
  (:class:`SweepCallback`), and every write retries while the database is locked.
- A job whose run with the same resolved config already FINISHED is skipped (``force=true``
  re-runs it). The config hash leaves out only what cannot change a result (``force``).
- A job that raises ends its run FAILED; one that received SIGINT or SIGTERM ends it KILLED,
  whatever exception the interrupt became on its way out (the signal handler records it);
  a job killed outright (SIGKILL, power loss) is marked KILLED by the next job on the same
  host, or by its sweep's parent process, which find its process gone. No job ever touches
  another live job's run. A process that was interrupted starts no further job.
- Metrics are buffered and written in batches; what was buffered is flushed before the run
  is closed, whatever the outcome.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, Iterator, List, Mapping, Optional, TypeVar
from urllib.parse import urlparse

import numpy as np
from omegaconf import DictConfig, OmegaConf

from sbrl import REPO_ROOT

log = logging.getLogger(__name__)
T = TypeVar("T")
# Reports download many small artifacts; MLflow's per-download progress bar is noise there.
os.environ.setdefault("MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR", "false")
# MLflow's INFO lines (creating or migrating a store's tables) are noise on a job's terminal.
os.environ.setdefault("MLFLOW_LOGGING_LEVEL", "WARNING")

#: Tag names (MLflow's own ``mlflow.*`` tags are set beside them).
TAG_FIGURE = "sbrl.figure"
TAG_ARM = "sbrl.arm"
TAG_SEED = "sbrl.seed"
TAG_PROFILE = "sbrl.profile"
TAG_KIND = "sbrl.kind"  # "job" for training runs, "report" for rendered reports
TAG_CONFIG_HASH = "sbrl.config_hash"
TAG_READING = "sbrl.reading"  # the reading of the text the job ran under (conf/reading/)
TAG_GIT = "sbrl.git_commit"
TAG_HOST = "sbrl.host"
TAG_PID = "sbrl.pid"
TAG_SWEEP = "sbrl.sweep"  # the id of the sweep (python -m sbrl -m ...) that started the run
TAG_JOB = "sbrl.job"  # the job's one-line label: figure, arm, seed and its other overrides
TAG_STUDY = "sbrl.study"  # the study (conf/study/<name>.yaml) a run belongs to; its swept
#: values are tagged ``sbrl.study.<parameter path>`` (TAG_STUDY_VALUE + path), its version
#: ``sbrl.study_version``
TAG_STUDY_VALUE = "sbrl.study."
TAG_STUDY_VERSION = "sbrl.study_version"
NOTE = "mlflow.note.content"  # the description the MLflow UI shows


# --------------------------------------------------------------------------------------
# Where runs go
# --------------------------------------------------------------------------------------
def tracking_uri() -> str:
    """``MLFLOW_TRACKING_URI`` if set, else the embedded SQLite store in the repo root."""
    return os.environ.get("MLFLOW_TRACKING_URI") or f"sqlite:///{REPO_ROOT / 'mlflow.db'}"


def artifact_location(uri: str, figure: str) -> Optional[str]:
    """For a local SQLite store, artifacts live beside the database in ``mlartifacts/``;
    for anything else (a tracking server) the server decides."""
    parsed = urlparse(uri)
    if parsed.scheme != "sqlite":
        return None
    db_path = Path(uri[len("sqlite:///"):])
    return (db_path.resolve().parent / "mlartifacts" / figure).as_uri()


_INITIALISED: set = set()


def client(uri: Optional[str] = None):
    """An MlflowClient on ``uri`` (default :func:`tracking_uri`).

    Opening a SQLite store creates or migrates its tables; two processes doing that at
    once collide ("table ... already exists", or a migration reading a half-made table).
    The first open per process and store is therefore serialised with an exclusive lock on
    a file beside the database.
    """
    from mlflow.tracking import MlflowClient

    uri = uri or tracking_uri()
    if uri in _INITIALISED or urlparse(uri).scheme != "sqlite":
        return MlflowClient(tracking_uri=uri)
    import fcntl

    db_path = Path(uri[len("sqlite:///"):])
    db_path.parent.mkdir(parents=True, exist_ok=True)
    with open(f"{db_path}.init-lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            mlflow_client = with_retry(MlflowClient, tracking_uri=uri)
            with_retry(mlflow_client.search_experiments, max_results=1)  # touch the store: tables ready
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    _INITIALISED.add(uri)
    return mlflow_client


def _transient(err: Exception) -> bool:
    """A locked/busy SQLite database, or two processes creating a new store's tables at once."""
    text = str(err).lower()
    return "locked" in text or "busy" in text or ("table" in text and "already exists" in text)


def with_retry(fn: Callable[..., T], *args: Any, attempts: int = 30, **kwargs: Any) -> T:
    """Call ``fn``, retrying with back-off while the SQLite store is busy (see ``_transient``).
    A job's SIGTERM/SIGINT arriving meanwhile is raised when the call returns
    (:func:`interrupts_deferred`)."""
    delay = 0.05
    with interrupts_deferred():
        for attempt in range(attempts):
            try:
                return fn(*args, **kwargs)
            except Exception as err:  # MlflowException wraps sqlalchemy's OperationalError
                if attempt + 1 == attempts or not _transient(err):
                    raise
                time.sleep(delay)
                delay = min(delay * 2, 2.0)
    raise AssertionError("unreachable")


#: Nesting depth of :func:`interrupts_deferred` and the signal that arrived inside it.
_DEFERRED: Dict[str, Any] = {"depth": 0, "pending": None}


@contextmanager
def interrupts_deferred():
    """Let a store call finish before a job's interrupt is raised. An exception raised by the
    signal handler in the middle of a SQLite write can leave that connection's transaction
    open, and the job's own next call (ending its run KILLED) then waits on the lock for
    ever. Inside this context the handler only records the signal; it is raised here, once
    the outermost deferred block is done."""
    _DEFERRED["depth"] += 1
    try:
        yield
    finally:
        _DEFERRED["depth"] -= 1
    if _DEFERRED["depth"] == 0 and _DEFERRED["pending"] is not None:
        signum, _DEFERRED["pending"] = _DEFERRED["pending"], None
        raise Interrupted(f"signal {signum}")


def ensure_experiment(mlflow_client, figure: str, caption: str = "") -> str:
    """The id of the figure's MLflow experiment, created (with its caption) if new.

    The experiment is tagged ``mlflow.experimentKind = custom_model_development`` (MLflow
    3's "Machine learning" kind; an existing experiment gets the tag if it has none), so
    MLflow 3 UIs that read the tag open it on its runs table, not on the GenAI traces
    onboarding. (Newer MLflow 3 UIs, 3.18 among them, decide the view by the sidebar's
    "GenAI / Model training" switch, or ``?workflowType=machine_learning`` in the URL.)
    """
    kind_tag, kind = "mlflow.experimentKind", "custom_model_development"
    exp = with_retry(mlflow_client.get_experiment_by_name, figure)
    if exp is None:
        tags = {kind_tag: kind}
        if caption:
            tags[NOTE] = caption
        try:
            exp_id = with_retry(
                mlflow_client.create_experiment,
                figure,
                artifact_location=artifact_location(tracking_uri(), figure),
                tags=tags,
            )
            return exp_id
        except Exception:  # another process created it first
            exp = with_retry(mlflow_client.get_experiment_by_name, figure)
            if exp is None:
                raise
    if caption and exp.tags.get(NOTE) != caption:
        with_retry(mlflow_client.set_experiment_tag, exp.experiment_id, NOTE, caption)
    if not exp.tags.get(kind_tag):
        with_retry(mlflow_client.set_experiment_tag, exp.experiment_id, kind_tag, kind)
    return exp.experiment_id


# --------------------------------------------------------------------------------------
# What identifies a job
# --------------------------------------------------------------------------------------
def job_config(cfg: DictConfig) -> Dict[str, Any]:
    """The resolved config of a job as plain data, without Hydra's own node."""
    data = OmegaConf.to_container(cfg, resolve=True)
    data.pop("hydra", None)
    data.pop("reading_changed", None)  # bookkeeping of sbrl.config.apply_reading, not the job's identity
    # a derived reading's cases (one per study's figure and arm) say how it is applied; the
    # settings it applied are in the config: a case added for another figure, or a case
    # that does not apply to this job, leaves the job as it is
    data.pop("reading_cases", None)
    return data


#: Options added after paper runs were stored, left out of a job's hash while they hold their
#: default None ("as before"), so that adding an option does not make every stored run stale.
OPTIONAL_KEYS = ("agent.transfer_tasks", "agent.task_episodes", "study")


def config_hash(cfg: DictConfig) -> str:
    """A stable hash of everything that determines a job's result (all but ``force``, and the
    :data:`OPTIONAL_KEYS` at None)."""
    data = job_config(cfg)
    data.pop("force", None)
    for path in OPTIONAL_KEYS:
        *parents, key = path.split(".")
        node = data
        for part in parents:
            node = node.get(part) if isinstance(node, dict) else None
        if isinstance(node, dict) and key in node and node[key] is None:
            del node[key]
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]


#: Overrides a run's name shows otherwise (arm, reading, study, seed) or leaves out.
_NAME_KEYS = ("experiment", "arm", "seed", "profile", "force", "reading", "study")


def run_name(cfg: DictConfig, overrides: Iterable[str] = ()) -> str:
    """The run's name in the MLflow UI: ``<arm>[·<reading>][·<study>][·<overrides>]·seed<k>``,
    e.g. ``rvm·tau_relative·seed0``, ``frvm·fig_6_2_gamma·fa.gamma=0.2·seed100``,
    ``frvm·fa.gamma=3.0·seed1``: every run of a figure that differs in config has its own
    name (the primary reading and the experiment's own settings are not named)."""
    parts = [str(cfg.arm)]
    reading = str(cfg.get("reading") or "primary")
    if reading != "primary":
        parts.append(reading)
    study = cfg.get("study")
    if study:
        parts.append(str(study.get("name")))
    parts += [o.lstrip("+~") for o in overrides if o.split("=", 1)[0].lstrip("+~") not in _NAME_KEYS]
    return "·".join(parts + [f"seed{int(cfg.seed)}"])


def study_tags(cfg: DictConfig) -> Dict[str, str]:
    """A study run's tags: the study's name and version, and each swept parameter's value
    (``sbrl.study.fa.gamma = 0.2``); {} for a run of no study."""
    study = cfg.get("study")
    if not study:
        return {}
    tags = {TAG_STUDY: str(study.get("name")), TAG_STUDY_VERSION: str(study.get("version", 1))}
    for path in study.get("parameters") or []:
        tags[TAG_STUDY_VALUE + str(path)] = str(OmegaConf.select(cfg, str(path)))
    return tags


def flatten(data: Mapping[str, Any], prefix: str = "") -> Dict[str, str]:
    """``{"fa": {"gamma": 0.1}}`` → ``{"fa.gamma": "0.1"}`` (MLflow params are strings)."""
    out: Dict[str, str] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, prefix=f"{name}."))
        else:
            out[name] = json.dumps(value) if isinstance(value, (list, tuple)) else str(value)
    return out


def git_commit() -> str:
    """The repository's HEAD commit, ``-dirty`` if the work tree has uncommitted changes outside
    ``reports/``."""
    try:
        sha = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=REPO_ROOT, capture_output=True, text=True, timeout=10
        ).stdout.strip()
        dirty = subprocess.run(
            # reports/ is output (rendered by `make reproduce-…` between figures), not code
            ["git", "status", "--porcelain", "--untracked-files=no", "--", ".", ":(exclude)reports"],
            cwd=REPO_ROOT, capture_output=True, text=True, timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return (sha or "unknown") + ("-dirty" if dirty else "")


def _pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists and has not exited (a zombie, a child killed but not
    yet waited for, counts as exited)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except (OSError, IndexError):
        return True


def run_pid(run) -> int:
    """The process id a job run was started by (0 if unknown)."""
    try:
        return int(run.data.tags.get(TAG_PID, "0") or 0)
    except ValueError:
        return 0


def search_all_runs(mlflow_client, experiment_ids: List[str], filter_string: str) -> List[Any]:
    """Every run matching ``filter_string`` (all result pages)."""
    runs: List[Any] = []
    token = None
    while True:
        page = with_retry(mlflow_client.search_runs, experiment_ids, filter_string=filter_string,
                          max_results=1000, page_token=token)
        runs.extend(page)
        token = page.token
        if not token:
            return runs


def reap_orphans(mlflow_client, experiment_id: str, sweep: Optional[str] = None) -> List[Any]:
    """Mark KILLED the RUNNING runs of this host whose process no longer exists (only those
    of ``sweep`` if given); returns them.

    Only a SIGKILL (or a crash of the interpreter itself) leaves a run RUNNING; the next job
    to start cleans it up, and a sweep's parent process does when its workers were killed.
    Runs of other hosts are left alone: their processes cannot be checked from here.
    """
    host = socket.gethostname()
    query = f"attributes.status = 'RUNNING' and tags.`{TAG_HOST}` = '{host}'"
    if sweep:
        query += f" and tags.`{TAG_SWEEP}` = '{sweep}'"
    reaped = []
    for run in search_all_runs(mlflow_client, [experiment_id], query):
        pid = run_pid(run)
        if pid and pid != os.getpid() and not _pid_alive(pid):
            with_retry(mlflow_client.set_terminated, run.info.run_id, status="KILLED")
            reaped.append(run)
    return reaped


def finished_hashes(mlflow_client, experiment_id: str) -> set:
    """The config hashes of the experiment's FINISHED job runs: one query for a whole sweep,
    whose jobs then skip without opening the store (:mod:`sbrl.progress`)."""
    runs = search_all_runs(mlflow_client, [experiment_id],
                           f"attributes.status = 'FINISHED' and tags.`{TAG_KIND}` = 'job'")
    return {run.data.tags[TAG_CONFIG_HASH] for run in runs if run.data.tags.get(TAG_CONFIG_HASH)}


def sweep_runs(mlflow_client, experiment_id: str, sweep: str, status: Optional[str] = None) -> List[Any]:
    """The job runs a sweep started (with ``status`` if given)."""
    query = f"tags.`{TAG_SWEEP}` = '{sweep}'"
    if status:
        query += f" and attributes.status = '{status}'"
    return search_all_runs(mlflow_client, [experiment_id], query)


class Interrupted(KeyboardInterrupt):
    """Raised in a job on SIGTERM or SIGINT, so that its run ends KILLED."""


#: The first SIGINT/SIGTERM a job's handler received in this process (None: none yet).
_SIGNAL: Dict[str, Optional[int]] = {"received": None}


def signal_received() -> Optional[int]:
    """The signal a job of this process was interrupted by, or None. Set by the handler
    itself, so it holds whatever exception the interrupt turned into (or if it was lost)."""
    return _SIGNAL["received"]


def clear_signal() -> None:
    """Forget a received signal (tests that call the handler directly)."""
    _SIGNAL["received"] = None


def causes(exc: Optional[BaseException]) -> Iterator[BaseException]:
    """``exc`` and the exceptions it was raised from (or while handling), outermost first."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        yield exc
        exc = exc.__cause__ or exc.__context__


def interrupted(exc: Optional[BaseException]) -> bool:
    """Whether ``exc`` is an interrupt, or was caused by one: an interrupt raised while a C
    extension runs Python code (numba loading a compiled function, say) can reach the job
    wrapped in another exception, e.g. ``SystemError: ... returned a result with an
    exception set``, whose cause is the interrupt."""
    return any(isinstance(cause, KeyboardInterrupt) for cause in causes(exc))


def _quiet_lost_interrupts(unraisable) -> None:
    """sys.unraisablehook during a job: an interrupt raised where Python can only print and
    drop it (a ctypes callback of numba's compiler, a ``__del__``) was recorded by the
    handler, and stops the job at its next :meth:`JobRun.log_metrics`; its traceback goes to
    the job's log file, not the terminal."""
    if isinstance(unraisable.exc_value, KeyboardInterrupt) and signal_received() is not None:
        log.info("an interrupt was dropped in %r; the job stops at its next metrics", unraisable.object,
                 extra={"console": False})
        return
    sys.__unraisablehook__(unraisable)


def _raise_interrupted(signum, frame):  # pragma: no cover - exercised through a subprocess
    if _SIGNAL["received"] is None:
        _SIGNAL["received"] = int(signum)
    if _DEFERRED["depth"]:
        _DEFERRED["pending"] = signum  # raised when the store call returns
        return
    raise Interrupted(f"signal {signum}")


# --------------------------------------------------------------------------------------
# One job's run
# --------------------------------------------------------------------------------------
#: (run id, label) of the runs this process ended KILLED: the interrupted command names them.
KILLED_HERE: List[Any] = []


class JobRun:
    """The MLflow run of one job, as a context manager.

    >>> with JobRun(cfg, overrides) as run:       # doctest: +SKIP
    ...     if not run.skipped:
    ...         run.log_metrics(step, {"rms": 0.03})
    ...         run.log_npz("snapshot", relevance_vectors=rv)

    ``skipped`` is True when a FINISHED run with the same config hash exists (then nothing
    is logged). The run ends FINISHED on a clean exit, KILLED if the job received SIGINT or
    SIGTERM (whatever exception that became: numba, for one, wraps an interrupt raised while
    it loads a compiled function in a ``SystemError``) or raised an interrupt, and FAILED on
    any other exception; the exception propagates. ``status`` holds the outcome afterwards.
    ``sweep`` (the id of the sweep that runs the job) and ``label`` (its one-line name) are
    tagged on the run, so that the sweep's parent can find and name its runs.
    """

    flush_every = 500

    def __init__(self, cfg: DictConfig, overrides: Iterable[str] = (), sweep: Optional[str] = None,
                 label: Optional[str] = None):
        self.cfg = cfg
        self.overrides = list(overrides)
        self.figure = str(cfg.figure)
        self.arm = str(cfg.arm)
        self.seed = int(cfg.seed)
        self.hash = config_hash(cfg)
        self.sweep = sweep
        self.label = label or f"{self.figure} {self.arm} seed={self.seed}"
        self.client = None  # opened on entry
        self.run_id: Optional[str] = None
        self.skipped = False
        self.status: Optional[str] = None
        self._buffer: List[Any] = []
        self._previous_handlers: Dict[int, Any] = {}
        self._previous_unraisable: Optional[Callable[..., Any]] = None

    # ----- lifecycle -------------------------------------------------------------------
    def __enter__(self) -> "JobRun":
        if signal_received() is not None:  # this process was interrupted: start nothing more
            raise Interrupted(f"signal {signal_received()}")
        self.client = client()
        exp_id = ensure_experiment(self.client, self.figure, str(self.cfg.get("caption", "")))
        reap_orphans(self.client, exp_id)
        if not self.cfg.get("force", False) and self._finished_before(exp_id):
            self.skipped = True
            return self
        tags = {
            TAG_FIGURE: self.figure,
            TAG_ARM: self.arm,
            TAG_SEED: str(self.seed),
            TAG_PROFILE: str(self.cfg.profile),
            TAG_READING: str(self.cfg.get("reading", "primary")),
            TAG_KIND: "job",
            TAG_CONFIG_HASH: self.hash,
            TAG_GIT: git_commit(),
            TAG_HOST: socket.gethostname(),
            TAG_PID: str(os.getpid()),
            TAG_JOB: self.label,
            NOTE: f"{self.cfg.get('caption', '')}\n\narm: {self.arm}, seed: {self.seed}, "
                  f"profile: {self.cfg.profile}",
            **study_tags(self.cfg),
        }
        if self.sweep:
            tags[TAG_SWEEP] = self.sweep
        # SIGTERM (and SIGINT, which a process started in the background inherits as
        # ignored) interrupt the job so that its run ends KILLED. Installed before the run
        # exists, so that no interrupt can leave it RUNNING.
        try:
            self._previous_handlers = {sig: signal.signal(sig, _raise_interrupted)
                                       for sig in (signal.SIGTERM, signal.SIGINT)}
        except ValueError:  # not the main thread: leave signals alone
            self._previous_handlers = {}
        if self._previous_handlers:
            self._previous_unraisable, sys.unraisablehook = sys.unraisablehook, _quiet_lost_interrupts
        try:
            run = with_retry(self.client.create_run, exp_id, tags=tags, run_name=run_name(self.cfg, self.overrides))
        except BaseException:
            self._restore_handlers()
            raise
        self.run_id = run.info.run_id
        try:
            self._log_config()
        except BaseException as err:  # the run exists: close it like any other outcome
            self.__exit__(type(err), err, err.__traceback__)
            raise
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        _DEFERRED["depth"] += 1  # a signal arriving now is recorded, not raised mid-close
        try:
            if self.run_id is None:
                return False
            if signal_received() is not None or interrupted(exc):
                status = "KILLED"
            elif exc_type is None:
                status = "FINISHED"
            else:
                status = "FAILED"
            self.status = status
            try:
                self.flush()
                if status == "FAILED":  # keep the traceback with the run: sweeps can swallow it
                    import traceback

                    text = "".join(traceback.format_exception(exc_type, exc, tb))
                    # the job's log file has it; its terminal gets one line (sbrl.progress)
                    log.error("%s failed:\n%s", self.label, text, extra={"console": False})
                    self.log_text("error.txt", text)
            finally:
                with_retry(self.client.set_terminated, self.run_id, status=status)
                if status == "KILLED":
                    KILLED_HERE.append((self.run_id, self.label))
        finally:
            _DEFERRED["depth"] -= 1
            _DEFERRED["pending"] = None  # the interrupt this close may have deferred is the one handled
            self._restore_handlers()
        if exc_type is None and signal_received() is not None:
            # the interrupt was swallowed on its way out, or arrived while the run closed
            raise Interrupted(f"signal {signal_received()}")
        return False

    def _restore_handlers(self) -> None:
        for sig, handler in self._previous_handlers.items():
            signal.signal(sig, handler)
        self._previous_handlers = {}
        if self._previous_unraisable is not None:
            sys.unraisablehook, self._previous_unraisable = self._previous_unraisable, None

    def _finished_before(self, exp_id: str) -> bool:
        runs = with_retry(
            self.client.search_runs,
            [exp_id],
            filter_string=f"tags.`{TAG_CONFIG_HASH}` = '{self.hash}' and attributes.status = 'FINISHED'",
            max_results=1,
        )
        return len(runs) > 0

    def _log_config(self) -> None:
        from mlflow.entities import Param

        data = job_config(self.cfg)
        for key in ("scales",):  # every profile's counts: noise in the params table
            data.pop(key, None)
        params = [Param(k, v[:6000]) for k, v in flatten(data).items()]
        for start in range(0, len(params), 100):
            with_retry(self.client.log_batch, self.run_id, params=params[start:start + 100])
        self.log_text("config.yaml", OmegaConf.to_yaml(OmegaConf.create(job_config(self.cfg))))
        self.log_text("overrides.yaml", OmegaConf.to_yaml(OmegaConf.create(self.overrides)))

    # ----- logging ---------------------------------------------------------------------
    def log_metrics(self, step: int, metrics: Mapping[str, float]) -> None:
        """Buffer one value per metric at ``step``; written in batches. A job whose interrupt
        was swallowed on its way (an exception raised in a ctypes callback of numba's
        compiler is printed and dropped) stops here."""
        from mlflow.entities import Metric

        if signal_received() is not None:
            raise Interrupted(f"signal {signal_received()}")
        now = int(time.time() * 1000)
        for key, value in metrics.items():
            self._buffer.append(Metric(key, float(value), now, int(step)))
        if len(self._buffer) >= self.flush_every:
            self.flush()

    def flush(self) -> None:
        while self._buffer:
            batch, self._buffer = self._buffer[:1000], self._buffer[1000:]
            with_retry(self.client.log_batch, self.run_id, metrics=batch)

    def set_tag(self, key: str, value: str) -> None:
        with_retry(self.client.set_tag, self.run_id, key, value)

    def log_text(self, name: str, text: str) -> None:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / name
            path.write_text(text)
            with_retry(self.client.log_artifact, self.run_id, str(path))

    def log_model(self, name: str, model) -> None:
        """Save a fitted model's own ``.npz`` snapshot (``model.save_npz``) as ``<name>.npz``;
        ``sbrl.fa.load_npz`` reloads it."""
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"{name}.npz"
            model.save_npz(path)
            with_retry(self.client.log_artifact, self.run_id, str(path))

    def log_npz(self, name: str, **arrays: np.ndarray) -> None:
        """Save arrays as ``<name>.npz`` (plain arrays, never pickles) among the artifacts."""
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"{name}.npz"
            np.savez(path, **{k: np.asarray(v) for k, v in arrays.items()})
            with_retry(self.client.log_artifact, self.run_id, str(path))


# --------------------------------------------------------------------------------------
# Reading what other jobs logged (figures that analyse another figure's trained agents)
# --------------------------------------------------------------------------------------
def find_job_run(figure: str, arm: str, seed: int, profile: str, reading: str = "primary",
                 config_hash: Optional[str] = None):
    """The latest FINISHED job run of (figure, arm, seed, profile) under ``reading`` (and of
    the config with ``config_hash``, if given), or None."""
    mlflow_client = client()
    exp = with_retry(mlflow_client.get_experiment_by_name, figure)
    if exp is None:
        return None
    runs = with_retry(
        mlflow_client.search_runs, [exp.experiment_id],
        filter_string=(f"attributes.status = 'FINISHED' and tags.`{TAG_KIND}` = 'job' and "
                       f"tags.`{TAG_ARM}` = '{arm}' and tags.`{TAG_SEED}` = '{seed}' and "
                       f"tags.`{TAG_PROFILE}` = '{profile}' and tags.`{TAG_READING}` = '{reading}'"
                       + (f" and tags.`{TAG_CONFIG_HASH}` = '{config_hash}'" if config_hash else "")),
        order_by=["attributes.start_time DESC"], max_results=1)
    return runs[0] if runs else None


def download_npz(run_id: str, name: str) -> Dict[str, np.ndarray]:
    """The arrays of a run's ``<name>.npz`` artifact (loaded without pickle)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = with_retry(client().download_artifacts, run_id, f"{name}.npz", tmp)
        with np.load(path, allow_pickle=False) as data:
            return {key: data[key] for key in data.files}


def download_model(run_id: str, name: str):
    """A model logged with :meth:`JobRun.log_model`, rebuilt by ``sbrl.fa.load_npz``."""
    from sbrl.fa import load_npz

    with tempfile.TemporaryDirectory() as tmp:
        path = with_retry(client().download_artifacts, run_id, f"{name}.npz", tmp)
        return load_npz(path)


# --------------------------------------------------------------------------------------
# Hydra callback: prepare the store before the jobs of a sweep start
# --------------------------------------------------------------------------------------
try:
    from hydra.experimental.callback import Callback
except ImportError:  # pragma: no cover
    Callback = object  # type: ignore[assignment,misc]


class SweepCallback(Callback):
    """The parent process of a sweep (``python -m sbrl -m ...``): before any job starts,
    creates the figure's experiment (and the SQLite schema) so that workers never race to
    create them, marks KILLED what killed jobs left RUNNING, and writes the sweep's state for
    its jobs (:func:`sbrl.progress.start_sweep`: its id, its number of jobs, the config
    hashes of the figure's FINISHED runs, from one query); at the end, one summary line."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        from sbrl import progress

        figure = config.get("figure")
        if not figure:
            return
        progress.forget_sweep(config)  # a former sweep's state in the same directory
        if not progress.verbose():
            # parallel jobs' per-job progress bars garble each other and the sweep's status
            # line (set before anything imports tqdm; joblib workers inherit it)
            os.environ.setdefault("TQDM_DISABLE", "1")
        mlflow_client = client()
        exp_id = ensure_experiment(mlflow_client, str(figure), str(config.get("caption", "")))
        reap_orphans(mlflow_client, exp_id)
        finished = () if config.get("force", False) else finished_hashes(mlflow_client, exp_id)
        progress.start_sweep(config, exp_id, finished)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from sbrl import progress

        progress.end_sweep()
