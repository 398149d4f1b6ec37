"""What a person sees while jobs and sweeps run, and how an interrupted command ends.

Terminal lines (logger ``sbrl.progress``; the console shows them and warnings, the job's log
file everything):

- one line per job when it starts, finishes, is skipped or fails, naming the figure, the
  arm, the seed and the job's other overrides (``skip fig-3.1 borvm seed=0
  fa.buffer_size=5``), with its number in the sweep (``job 4/30``) and, at the end, how long
  it ran;
- in a sweep whose stderr is a terminal, a status line under them (jobs done of N, jobs
  running, elapsed time, ETA), redrawn whenever a line is printed;
- the per-minibatch / per-episode INFO detail of ``experiments/`` and ``sbrl/agents/`` goes
  to the job's log file only (its numbers are the run's MLflow metrics), unless
  ``SBRL_VERBOSE=1`` is set.

A sweep's parent process (:class:`sbrl.tracking.SweepCallback`) writes ``<sweep
dir>/.sbrl/sweep.json`` before any job starts: the sweep's id (tagged on its runs), its
number of jobs, and the config hashes of the figure's FINISHED runs, from one store query.
A job whose hash is among them is skipped before it imports its experiment or opens the
store. Jobs append their starts and ends to ``<sweep dir>/.sbrl/events`` (the status line
counts them).

Interrupts: a job that receives SIGINT/SIGTERM ends its run KILLED
(:class:`sbrl.tracking.JobRun`). In a
joblib sweep, whose workers the parent kills outright once it sees an interrupt, the parent
first waits (up to :data:`GRACE_SECONDS`) for its workers to end their runs themselves,
forwarding the signal to any it may not have reached, then marks KILLED whatever they left
RUNNING. The command prints one line per job marked KILLED and how to resume, and exits
with status 128 + the signal.

A joblib worker killed outright (SIGKILL: the out-of-memory killer): loky fails every job
of the sweep and kills the other workers. Before it does, their running jobs are asked to
stop (SIGTERM), so that their runs end KILLED with their metrics flushed; the parent marks
the dead worker's run KILLED, prints one line per KILLED job (why) and how to resume, and
exits with status 1 (:func:`lost_workers_reported`, :func:`report_lost_worker`).
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import shlex
import shutil
import signal
import sys
import time
import uuid
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

log = logging.getLogger("sbrl.progress")

#: ``SBRL_VERBOSE=1``: the console shows every INFO line (minibatches, episodes) too.
VERBOSE_ENV = "SBRL_VERBOSE"
#: Overrides a job's line names on their own (figure, arm, seed) or leaves out.
_NAMED_KEYS = ("experiment", "arm", "seed", "profile", "force")
#: How long an interrupted joblib sweep waits for its workers to end their runs.
GRACE_SECONDS = 30.0
STATE_DIR = ".sbrl"


def verbose() -> bool:
    return os.environ.get(VERBOSE_ENV, "").strip().lower() in ("1", "true", "yes", "on")


_env_verbose = verbose


def duration(seconds: float) -> str:
    """``4.2 s``, ``3 min 05 s``, ``1 h 02 min``."""
    if seconds < 60:
        return f"{seconds:.1f} s"
    minutes, secs = divmod(int(round(seconds)), 60)
    if minutes < 60:
        return f"{minutes} min {secs:02d} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min"


def job_label(cfg, overrides: Sequence[str] = ()) -> str:
    """``fig-3.1 borvm seed=0 fa.buffer_size=5``: the job's figure, arm and seed, and its
    other overrides (the experiment, profile and ``force`` left out, and the reading when it
    is the primary one)."""
    extra = [o for o in overrides if o.split("=", 1)[0].lstrip("+~") not in _NAMED_KEYS and o != "reading=primary"]
    return " ".join([str(cfg.figure), str(cfg.arm), f"seed={int(cfg.seed)}", *extra])


# --------------------------------------------------------------------------------------
# The sweep's shared state: <sweep dir>/.sbrl/
# --------------------------------------------------------------------------------------
class Sweep:
    """What a sweep's parent tells its jobs (``sweep.json``) and what the jobs report back
    (``events``, one JSON line per job start or end, appended atomically)."""

    def __init__(self, directory, id: str, figure: str, total: Optional[int], parallel: int,
                 started: float, finished: Sequence[str] = ()):
        self.dir = Path(directory)
        self.id = id
        self.figure = figure
        self.total = total
        self.parallel = max(1, int(parallel))
        self.started = started
        self.finished = frozenset(finished)

    @property
    def _state(self) -> Path:
        return self.dir / STATE_DIR

    def write(self) -> None:
        self._state.mkdir(parents=True, exist_ok=True)
        data = {"id": self.id, "figure": self.figure, "total": self.total, "parallel": self.parallel,
                "started": self.started, "finished": sorted(self.finished)}
        tmp = self._state / f"sweep.json.{os.getpid()}"
        tmp.write_text(json.dumps(data))
        os.replace(tmp, self._state / "sweep.json")
        (self._state / "events").write_text("")

    @classmethod
    def read(cls, directory) -> Optional["Sweep"]:
        try:
            data = json.loads((Path(directory) / STATE_DIR / "sweep.json").read_text())
            return cls(directory, data["id"], data["figure"], data.get("total"), data.get("parallel", 1),
                       data["started"], data.get("finished", ()))
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def record(self, **event: Any) -> None:
        line = json.dumps(dict(event, t=time.time())) + "\n"
        try:
            fd = os.open(self._state / "events", os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
            try:
                os.write(fd, line.encode())
            finally:
                os.close(fd)
        except OSError:
            pass  # progress is a convenience: never fail a job over it

    def events(self) -> List[Dict[str, Any]]:
        try:
            text = (self._state / "events").read_text()
        except OSError:
            return []
        events = []
        for line in text.splitlines():
            try:
                events.append(json.loads(line))
            except ValueError:
                continue
        return events

    def counts(self) -> Dict[str, int]:
        counts = {"start": 0, "finished": 0, "skipped": 0, "failed": 0, "killed": 0}
        for event in self.events():
            counts[event.get("event", "")] = counts.get(event.get("event", ""), 0) + 1
        return counts

    def status_line(self) -> str:
        """``fig-3.1 sweep: 12/30 done (8 skipped), 2 running, 1 min 02 s elapsed, ETA ~3 min``."""
        events = self.events()
        ends = [e for e in events if e.get("event") in ("finished", "skipped", "failed", "killed")]
        started = sum(1 for e in events if e.get("event") == "start")
        ran = [float(e["seconds"]) for e in ends if e.get("event") == "finished" and "seconds" in e]
        skipped = sum(1 for e in ends if e.get("event") == "skipped")
        failed = sum(1 for e in ends if e.get("event") == "failed")
        done = len(ends)
        running = max(0, started - (done - skipped))
        of = f"/{self.total}" if self.total else ""
        details = ", ".join(f"{n} {what}" for n, what in ((skipped, "skipped"), (failed, "failed")) if n)
        text = f"{self.figure} sweep: {done}{of} done" + (f" ({details})" if details else "")
        text += f", {running} running, {duration(time.time() - self.started)} elapsed"
        if self.total and ran and done < self.total:
            eta = (self.total - done) * (sum(ran) / len(ran)) / self.parallel
            text += f", ETA ~{duration(eta)}"
        return text


# --------------------------------------------------------------------------------------
# One job's lines
# --------------------------------------------------------------------------------------
#: The sweep this process runs jobs of (the console handler draws its status line).
_CURRENT: Dict[str, Any] = {"sweep": None}


class Job:
    """The terminal lines of one job, and its entries in its sweep's events."""

    def __init__(self, cfg, overrides: Sequence[str] = (), num: Optional[int] = None,
                 sweep: Optional[Sweep] = None, log_file: Optional[Path] = None):
        self.cfg = cfg
        self.label = job_label(cfg, overrides)
        self.num = num
        self.sweep = sweep
        self.log_file = log_file
        self.t0 = time.perf_counter()  # the job's time: from here (its start in this process)
        _CURRENT["sweep"] = sweep

    @classmethod
    def from_hydra(cls, cfg, overrides: Sequence[str] = ()) -> "Job":
        """The job Hydra launched: its number and sweep from Hydra's config."""
        from hydra.core.hydra_config import HydraConfig
        from hydra.types import RunMode

        try:
            hc = HydraConfig.get()
        except ValueError:
            return cls(cfg, overrides)
        # warnings through logging: to the log file, and to the console below its status line
        logging.captureWarnings(True)
        log_file = Path(str(hc.runtime.output_dir)) / f"{hc.job.name}.log"
        if hc.mode != RunMode.MULTIRUN:
            return cls(cfg, overrides, log_file=log_file)
        num = hc.job.get("num")
        return cls(cfg, overrides, num=None if num is None else int(num), sweep=Sweep.read(hc.sweep.dir),
                   log_file=log_file)

    @property
    def sweep_id(self) -> Optional[str]:
        return self.sweep.id if self.sweep is not None else None

    def _number(self) -> str:
        if self.num is None:
            return ""
        total = f"/{self.sweep.total}" if self.sweep is not None and self.sweep.total else ""
        return f" (job {self.num + 1}{total})"

    def finished_before(self) -> bool:
        """Whether the sweep's parent found a FINISHED run with this job's config."""
        if self.sweep is None or not self.sweep.finished or self.cfg.get("force", False):
            return False
        from sbrl.tracking import config_hash

        return config_hash(self.cfg) in self.sweep.finished

    def _record(self, event: str, **extra: Any) -> None:
        if self.sweep is not None:
            self.sweep.record(event=event, num=self.num, **extra)

    def skipped(self, why: str = "already FINISHED (force=true re-runs it)") -> None:
        self._record("skipped")
        log.info("skip     %s%s: %s", self.label, self._number(), why)

    def started(self) -> None:
        if self.sweep is not None:
            _thread_lock_for_tqdm()
        self._record("start")
        log.info("start    %s%s", self.label, self._number())

    def ended(self, run, err: Optional[BaseException] = None) -> None:
        """The job's last line, by its run's final status."""
        if run is None or run.run_id is None:
            return  # it never started a run (interrupted before, or the store failed)
        seconds = time.perf_counter() - self.t0
        status = run.status or ("FINISHED" if err is None else "FAILED")
        if status == "FINISHED":
            self._record("finished", seconds=seconds)
            log.info("finished %s%s in %s", self.label, self._number(), duration(seconds))
        elif status == "KILLED":
            self._record("killed", seconds=seconds)
            # the interrupted command names every job it marked KILLED (report_interrupt)
            log.info("KILLED   %s%s after %s", self.label, self._number(), duration(seconds),
                     extra={"console": False})
        else:
            self._record("failed", seconds=seconds)
            where = f"{self.log_file} and " if self.log_file else ""
            log.error("FAILED   %s%s after %s: %s (traceback in %serror.txt of run %s)", self.label,
                      self._number(), duration(seconds), _one_line(err), where, run.run_id)


def _thread_lock_for_tqdm() -> None:
    """tqdm's default lock holds a multiprocessing semaphore. A joblib worker is killed
    outright when its sweep is interrupted (after its run is closed), leaking it, and
    Python's resource tracker then warns about leaked semaphores as the command exits. The
    bars of separate processes share no lock anyway: a thread lock does."""
    try:
        import threading

        from tqdm import tqdm
    except ImportError:  # pragma: no cover
        return
    if "_lock" not in tqdm.__dict__:
        tqdm.set_lock(threading.RLock())


def _one_line(err: Optional[BaseException]) -> str:
    if err is None:
        return "failed"
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0]}" if text else type(err).__name__


# --------------------------------------------------------------------------------------
# The console (conf/hydra/job_logging/sbrl.yaml)
# --------------------------------------------------------------------------------------
class ConsoleFilter(logging.Filter):
    """The console shows the job lines (``sbrl.progress``) and warnings; every INFO line
    too with ``SBRL_VERBOSE=1``. A record logged with ``extra={"console": False}`` goes to
    the log file only."""

    def __init__(self, name: str = "", verbose: Any = None):
        super().__init__(name)
        self.verbose = _env_verbose() if verbose is None else str(verbose).lower() in ("1", "true", "yes", "on")

    def filter(self, record: logging.LogRecord) -> bool:
        if getattr(record, "console", True) is False:
            return False
        return record.name == log.name or self.verbose or record.levelno >= logging.WARNING


class ConsoleFormatter(logging.Formatter):
    """``[17:46:57] start fig-3.1 ...`` for the job lines, ``[17:46:57][name][LEVEL] ...``
    for anything else."""

    def __init__(self, datefmt: str = "%H:%M:%S"):
        super().__init__(datefmt=datefmt)

    def format(self, record: logging.LogRecord) -> str:
        record.message = record.getMessage()
        stamp = self.formatTime(record, self.datefmt)
        if record.name == log.name and record.levelno < logging.WARNING:
            text = f"[{stamp}] {record.message}"
        elif record.name == "py.warnings":  # "path:line: Category: text" and the source line
            text = f"[{stamp}][{record.levelname}] {record.message.strip().splitlines()[0]}"
        else:
            text = f"[{stamp}][{record.name}][{record.levelname}] {record.message}"
        if record.exc_info:
            text += "\n" + self.formatException(record.exc_info)
        return text


def _status_target():
    """stderr when it is a terminal and this process runs or launched a sweep, else None."""
    if _CURRENT["sweep"] is None and _PARENT.get("sweep") is None:
        return None
    try:
        return sys.stderr if sys.stderr.isatty() else None
    except (AttributeError, ValueError):
        return None


def _draw(stream, text: str) -> None:
    width = shutil.get_terminal_size((100, 20)).columns
    stream.write("\r\033[K" + text[: max(10, width - 1)])
    stream.flush()


def clear_status() -> None:
    stream = _status_target()
    if stream is not None:
        stream.write("\r\033[K")
        stream.flush()


class ConsoleHandler(logging.StreamHandler):
    """A StreamHandler that keeps the sweep's status line (stderr, a terminal) under the
    lines it prints."""

    def emit(self, record: logging.LogRecord) -> None:
        status = _status_target()
        if status is None or _CURRENT["sweep"] is None:
            return super().emit(record)
        try:
            status.write("\r\033[K")
            status.flush()
            super().emit(record)
            _draw(status, _CURRENT["sweep"].status_line())
        except Exception:  # pragma: no cover - a display problem must not fail the job
            self.handleError(record)


# --------------------------------------------------------------------------------------
# The sweep's parent process
# --------------------------------------------------------------------------------------
#: The sweep this process launched (set by SweepCallback.on_multirun_start).
_PARENT: Dict[str, Any] = {}


def count_jobs(config) -> Optional[int]:
    """The number of jobs Hydra's basic sweeper makes of the command line and the
    experiment's ``hydra.sweeper.params`` (None for another sweeper)."""
    from sbrl.app import _expand

    sweeper = config.hydra.sweeper
    if not str(sweeper.get("_target_", "")).endswith("BasicSweeper"):
        return None
    try:
        params = [f"{k}={v}" for k, v in (sweeper.get("params") or {}).items()]
        return len(_expand(params + list(config.hydra.overrides.task)))
    except Exception:  # the sweeper itself reports a bad sweep
        return None


def _launcher(config) -> str:
    return str(config.hydra.launcher.get("_target_", ""))


def _parallel(config) -> int:
    launcher = config.hydra.launcher
    if "joblib" in _launcher(config).lower():
        n = int(launcher.get("n_jobs") or 1)
        return n if n > 0 else max(1, (os.cpu_count() or 1) + 1 + n)
    return int(launcher.get("array_parallelism") or 1)


def forget_sweep(config) -> None:
    """Remove a former sweep's state from the sweep directory (its jobs must not read it
    should this sweep's state not be written)."""
    try:
        (Path(str(config.hydra.sweep.dir)) / STATE_DIR / "sweep.json").unlink()
    except OSError:
        pass


def start_sweep(config, experiment_id: str, finished: Sequence[str]) -> Sweep:
    """Write the sweep's state for its jobs, announce it, and (joblib) take over Ctrl-C."""
    sweep = Sweep(str(config.hydra.sweep.dir), uuid.uuid4().hex, str(config.figure), count_jobs(config),
                  _parallel(config), time.time(), finished)
    sweep.write()
    _PARENT.clear()
    _PARENT.update(sweep=sweep, experiment_id=experiment_id, signal=None)
    total = f"{sweep.total} jobs" if sweep.total else "jobs"
    print(f"{sweep.figure} sweep: {total}, {sweep.parallel} at a time; outputs in {sweep.dir}", flush=True)
    if "joblib" in _launcher(config).lower():
        try:
            _PARENT["handlers"] = {sig: signal.signal(sig, _on_parent_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
        except ValueError:  # not the main thread
            pass
    return sweep


def end_sweep() -> None:
    """The sweep's last line: how many jobs finished, were skipped, failed."""
    sweep = _PARENT.get("sweep")
    for sig, handler in _PARENT.pop("handlers", {}).items():
        signal.signal(sig, handler)
    if sweep is None:
        return
    counts = sweep.counts()
    parts = [f"{counts[k]} {k}" for k in ("finished", "skipped", "failed", "killed") if counts.get(k)]
    clear_status()
    print(f"{sweep.figure} sweep done in {duration(time.time() - sweep.started)}: "
          f"{', '.join(parts) or 'no jobs'}", flush=True)


def _child_alive(pid: int) -> bool:
    """Whether ``pid`` is a live child of this process (a joblib worker)."""
    from sbrl.tracking import _pid_alive

    if not pid or pid == os.getpid() or not _pid_alive(pid):
        return False
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return int(stat.read().rsplit(")", 1)[1].split()[1]) == os.getpid()
    except (OSError, IndexError, ValueError):
        return False


def _on_parent_signal(signum, frame):  # pragma: no cover - exercised through a subprocess
    """The parent of a joblib sweep got SIGINT/SIGTERM. joblib SIGKILLs its workers as soon
    as the interrupt reaches it, before they can end their runs: first wait for them to
    end their runs KILLED (the terminal's Ctrl-C reached them too; the signal is forwarded
    to those it may not have reached), then let the interrupt through."""
    if _PARENT.get("signal") is not None:
        raise KeyboardInterrupt  # a second Ctrl-C: stop waiting
    _PARENT["signal"] = int(signum)
    try:
        _wait_for_workers(int(signum))
    except KeyboardInterrupt:
        raise
    except Exception as err:  # the store is unreachable: the runs are closed afterwards
        print(f"sbrl: could not wait for the running jobs: {err}", file=sys.stderr)
    raise KeyboardInterrupt


def _wait_for_workers(signum: int, grace: float = GRACE_SECONDS, forward_after: float = 1.0,
                      why: str = "interrupted", escape: str = "Ctrl-C again to stop at once",
                      stop_on_interrupt: bool = False) -> set:
    """Wait (up to ``grace`` seconds) until no live worker has a RUNNING run of this sweep,
    sending ``signum`` after ``forward_after`` seconds to those that still have one; returns
    the pids it signalled. ``why`` and ``escape`` make the line it prints once it waits.
    ``stop_on_interrupt``: stop waiting once the parent is interrupted (when it waits in
    another thread than the parent's signal handler)."""
    from sbrl import tracking

    sweep, exp_id = _PARENT["sweep"], _PARENT["experiment_id"]
    mlflow_client = tracking.client()
    start = time.monotonic()
    announced = False
    signalled: set = set()
    while time.monotonic() - start < grace and not (stop_on_interrupt and _PARENT.get("signal") is not None):
        running = tracking.sweep_runs(mlflow_client, exp_id, sweep.id, "RUNNING")
        alive = [tracking.run_pid(r) for r in running if _child_alive(tracking.run_pid(r))]
        if not alive:
            break
        if not announced:
            clear_status()
            print(f"{why}: waiting for {len(alive)} running job(s) to end their runs ({escape})",
                  file=sys.stderr, flush=True)
            announced = True
        if time.monotonic() - start >= forward_after:
            for pid in set(alive) - signalled:  # e.g. `kill <parent pid>`: the workers never got the signal
                try:
                    os.kill(pid, signum)
                except OSError:
                    pass
                signalled.add(pid)
        time.sleep(0.2)
    return signalled


def _close_killed_workers_runs(wait: float) -> Tuple[List[Any], set]:
    """The runs of this process's sweep, and the ids of those it marked KILLED: once its
    killed workers' processes are gone (up to ``wait`` seconds), the runs they left RUNNING."""
    from sbrl import tracking

    sweep = _PARENT.get("sweep")
    if sweep is None:
        return [], set()
    mlflow_client = tracking.client()
    exp_id = _PARENT["experiment_id"]
    deadline = time.monotonic() + wait
    while True:
        running = tracking.sweep_runs(mlflow_client, exp_id, sweep.id, "RUNNING")
        if not any(_child_alive(tracking.run_pid(r)) for r in running) or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    reaped = {run.info.run_id for run in tracking.reap_orphans(mlflow_client, exp_id, sweep=sweep.id)}
    runs = sorted(tracking.sweep_runs(mlflow_client, exp_id, sweep.id), key=lambda r: r.info.start_time or 0)
    return runs, reaped


def close_left_running() -> None:
    """After a sweep stopped on an error (a worker died, a job failed): mark KILLED what
    the workers joblib then killed left RUNNING, one line each."""
    from sbrl import tracking

    if _PARENT.get("sweep") is None:
        return
    before = {run_id for run_id, _ in tracking.KILLED_HERE}
    try:
        reaped = tracking.reap_orphans(tracking.client(), _PARENT["experiment_id"], sweep=_PARENT["sweep"].id)
    except Exception:  # the store is unreachable: the next job reaps them
        return
    clear_status()
    for run in reaped:
        if run.info.run_id not in before:
            print(f"KILLED {run.data.tags.get(tracking.TAG_JOB) or run.info.run_name} (its worker was "
                  f"stopped with the sweep)", file=sys.stderr)


def report_interrupt(err: Optional[BaseException] = None) -> int:
    """After an interrupt reached the command (``err``: the KeyboardInterrupt, maybe a
    worker's): close what the killed workers left RUNNING, print one line per job marked
    KILLED and how to resume; returns the exit status."""
    import re

    from sbrl import tracking

    told = re.fullmatch(r"signal (\d+)", str(err or ""))
    signum = (_PARENT.get("signal") or tracking.signal_received() or (int(told.group(1)) if told else None)
              or int(signal.SIGINT))
    killed: Dict[str, str] = {run_id: label for run_id, label in tracking.KILLED_HERE}
    sweep = _PARENT.get("sweep")
    left_running: List[str] = []
    if sweep is not None:
        try:
            for run in _close_killed_workers_runs(wait=10)[0]:
                label = run.data.tags.get(tracking.TAG_JOB) or run.info.run_name
                if run.info.status == "KILLED":
                    killed.setdefault(run.info.run_id, label)
                elif run.info.status == "RUNNING":
                    left_running.append(label)
        except Exception as err:  # the store is unreachable: the next job reaps the runs
            print(f"sbrl: could not check the sweep's runs: {err}", file=sys.stderr)
    clear_status()
    try:
        name = signal.Signals(signum).name
    except ValueError:
        name = f"signal {signum}"
    for label in killed.values():
        print(f"KILLED {label} (interrupted by {name})", file=sys.stderr)
    for label in left_running:
        print(f"RUNNING {label}: its process is still alive; the next job marks it KILLED once it "
              f"ends", file=sys.stderr)
    if not killed and not left_running:
        print(f"interrupted by {name}: no job was running", file=sys.stderr)
    _print_resume()
    return 128 + int(signum)


def _print_resume() -> None:
    command = " ".join(shlex.quote(a) for a in [Path(sys.executable).name, "-m", "sbrl", *sys.argv[1:]])
    print(f"to resume, run the same command again (its FINISHED jobs are skipped): {command}",
          file=sys.stderr, flush=True)


# --------------------------------------------------------------------------------------
# A worker killed outright
# --------------------------------------------------------------------------------------
class WorkerLost(BaseException):
    """A joblib worker of the sweep died (SIGKILL: the out-of-memory killer, ``kill -9``).
    Raised in place of loky's ``TerminatedWorkerError`` (its cause), and not an Exception,
    so that it passes Hydra's error report (a traceback) to :func:`report_lost_worker`, as an
    interrupt passes to :func:`report_interrupt`."""


def _lost_worker(err: BaseException) -> bool:
    """Whether ``err`` (or a cause) is loky's error for a worker that died."""
    from sbrl.tracking import causes

    return any(type(cause).__name__ == "TerminatedWorkerError" for cause in causes(err))


def _stop_running_jobs() -> None:
    """A worker died: loky fails every job of the sweep and SIGKILLs the other workers next.
    Their running jobs are first asked to stop (SIGTERM), so that their runs end KILLED with
    their metrics flushed; the workers' pids go to ``_PARENT["stopped"]``."""
    if _PARENT.get("sweep") is None:
        return
    try:
        _PARENT["stopped"] = _wait_for_workers(int(signal.SIGTERM), forward_after=0.0,
                                               why="a worker died; stopping the other jobs",
                                               escape="Ctrl-C to stop at once", stop_on_interrupt=True)
    except Exception as err:  # the store is unreachable: the parent reaps the runs afterwards
        print(f"sbrl: could not stop the running jobs: {err}", file=sys.stderr)


@contextlib.contextmanager
def lost_workers_reported():
    """While a sweep runs in this (parent) process: when loky finds a joblib worker dead, the
    other running jobs end their runs KILLED before loky kills their workers
    (:func:`_stop_running_jobs`; loky fails their jobs whatever they do, so they cannot
    finish), and its TerminatedWorkerError leaves the launcher as :class:`WorkerLost`.

    loky's hook is its executor manager's ``terminate_broken`` (a private method: if a
    joblib release renames it, a worker's death still ends the sweep with the summary, the
    other runs reaped KILLED without their last metrics)."""
    from unittest import mock

    from hydra_plugins.hydra_joblib_launcher.joblib_launcher import JoblibLauncher
    from joblib.externals.loky import process_executor

    manager = getattr(process_executor, "_ExecutorManagerThread", None)
    terminate_broken = getattr(manager, "terminate_broken", None)
    launch = JoblibLauncher.launch

    def stop_jobs_then_terminate(self, bpe):
        _stop_running_jobs()
        terminate_broken(self, bpe)

    def launch_reporting_lost_workers(self, *args, **kwargs):
        try:
            return launch(self, *args, **kwargs)
        except Exception as err:
            if _lost_worker(err):
                raise WorkerLost(str(err)) from err
            raise

    with contextlib.ExitStack() as patches:
        if terminate_broken is not None:
            patches.enter_context(mock.patch.object(manager, "terminate_broken", stop_jobs_then_terminate))
        patches.enter_context(mock.patch.object(JoblibLauncher, "launch", launch_reporting_lost_workers))
        yield


def report_lost_worker(err: WorkerLost) -> int:
    """After a worker of the sweep died: mark KILLED what it left RUNNING, print one line per
    job of the sweep that ended KILLED (why), how many did not start, and how to resume;
    returns the exit status (1)."""
    import re

    from sbrl import tracking

    codes = re.search(r"exit codes of the workers are \{(.*?)\}", str(err))
    how = codes.group(1) if codes else "killed outright"
    died = f"its worker process died: {how}, as the out-of-memory killer does"
    stopped = _PARENT.get("stopped") or set()
    sweep = _PARENT.get("sweep")
    runs, reaped = [], set()
    try:
        runs, reaped = _close_killed_workers_runs(wait=10)
    except Exception as store_err:  # the store is unreachable: the next job reaps the runs
        print(f"sbrl: could not check the sweep's runs: {store_err}", file=sys.stderr)
    clear_status()
    for run in runs:
        label = run.data.tags.get(tracking.TAG_JOB) or run.info.run_name
        if run.info.run_id in reaped and tracking.run_pid(run) not in stopped:
            print(f"KILLED {label} ({died})", file=sys.stderr)
        elif run.info.run_id in reaped:
            print(f"KILLED {label} (stopped because a worker died; killed before it closed its run: its last "
                  f"metrics are lost)", file=sys.stderr)
        elif run.info.status == "KILLED":
            print(f"KILLED {label} (stopped because a worker died; its metrics are kept)", file=sys.stderr)
        elif run.info.status == "RUNNING":
            print(f"RUNNING {label}: its process is still alive; the next job marks it KILLED once it ends",
                  file=sys.stderr)
    if sweep is not None and sweep.total:
        counts = sweep.counts()
        not_started = sweep.total - counts["start"] - counts["skipped"]
        if not_started > 0:
            print(f"{not_started} of the sweep's {sweep.total} jobs did not start", file=sys.stderr)
    _print_resume()
    return 1
