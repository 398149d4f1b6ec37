"""Interrupted, killed and skipped jobs, and what the terminal shows while jobs run.

A job that receives SIGINT/SIGTERM ends its run KILLED whatever exception the interrupt
became; Ctrl-C on a parallel sweep leaves no run RUNNING and names the jobs it marked KILLED;
the terminal gets one line per job (figure, arm, seed, its other overrides), and the INFO
detail goes to the job's log file. Every test uses its own temporary MLflow store.
"""

from __future__ import annotations

import logging
import os
import pty
import signal
import subprocess
import sys
import time

import pytest

from conftest import job_runs, run_cli, store_uri
from sbrl import app, progress, tracking


@pytest.fixture(autouse=True)
def no_signal_left():
    """Tests that call the job's signal handler directly leave no received signal behind
    (a process that received one starts no further job)."""
    tracking.clear_signal()
    yield
    tracking.clear_signal()


def _env(uri, **extra):
    return dict(os.environ, MLFLOW_TRACKING_URI=uri, MPLBACKEND="Agg", **extra)


# --------------------------------------------------------------------------------------
# Interrupted and killed jobs
# --------------------------------------------------------------------------------------
def _start_long_job(uri, tmp_path, seed):
    """A fig-3.1 job streaming many samples: long enough to be interrupted mid-run."""
    args = [sys.executable, "-m", "sbrl", "experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/orvm",
            f"seed={seed}", "data.n_samples=200000", f"hydra.run.dir={tmp_path / f'long-{seed}'}"]
    return subprocess.Popen(args, env=_env(uri), cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _wait_for_running(uri, seed, process, timeout=180):
    """The run id once the job is RUNNING and has logged metrics: its training loop runs
    (numba compilation, which defers signals, is over)."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        assert process.poll() is None, process.stderr.read().decode()[-2000:]
        for run in job_runs(uri, "fig-3.1"):
            if run.data.tags.get("sbrl.seed") == str(seed) and run.info.status == "RUNNING" and run.data.metrics:
                return run.info.run_id
        time.sleep(0.5)
    raise AssertionError("the job never started its run")


@pytest.mark.parametrize("how", ["SIGTERM", "SIGINT"])
def test_interrupted_job_ends_killed_and_leaves_other_runs_intact(how, tmp_path, monkeypatch):
    uri = store_uri(tmp_path)
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    done = app.run_job(app.compose_job(["experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/orvm", "seed=0"]))
    before = tracking.client().get_run(done)

    process = _start_long_job(uri, tmp_path, seed=9)
    run_id = _wait_for_running(uri, 9, process)
    process.send_signal(getattr(signal, how))
    assert process.wait(timeout=60) != 0
    assert tracking.client().get_run(run_id).info.status == "KILLED"
    after = tracking.client().get_run(done)
    assert after.info.status == "FINISHED" and after.data.metrics == before.data.metrics
    stderr = process.stderr.read().decode()
    assert "Traceback" not in stderr
    assert "KILLED fig-3.1 orvm seed=9 data.n_samples=200000" in stderr
    assert "run the same command again" in stderr


def test_sigkilled_job_is_marked_killed_by_the_next_job(tmp_path, monkeypatch):
    uri = store_uri(tmp_path)
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    process = _start_long_job(uri, tmp_path, seed=8)
    run_id = _wait_for_running(uri, 8, process)
    process.kill()
    process.wait(timeout=60)
    assert tracking.client().get_run(run_id).info.status == "RUNNING"  # nobody could close it
    app.run_job(app.compose_job(["experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/orvm", "seed=0"]))
    assert tracking.client().get_run(run_id).info.status == "KILLED"
    statuses = sorted(r.info.status for r in job_runs(uri, "fig-3.1"))
    assert statuses == ["FINISHED", "KILLED"]


def test_an_interrupt_during_a_store_call_is_raised_when_it_returns():
    """The job's signal handler only records a signal that arrives inside a store call
    (nested or not); the outermost call's end raises it, so no write is cut in half."""
    calls = []

    def store_call():
        tracking._raise_interrupted(signal.SIGTERM, None)  # as if the signal arrived now
        calls.append("finished")
        return "result"

    with pytest.raises(tracking.Interrupted, match=f"signal {int(signal.SIGTERM)}"):
        with tracking.interrupts_deferred():
            assert tracking.with_retry(store_call) == "result"  # the nested block does not raise
            calls.append("after the call")
    assert calls == ["finished", "after the call"]
    assert tracking.with_retry(lambda: "quiet") == "quiet"  # nothing left pending
    with pytest.raises(tracking.Interrupted):
        tracking._raise_interrupted(signal.SIGINT, None)  # outside a store call: at once


def test_an_interrupt_wrapped_by_an_extension_still_counts_as_an_interrupt():
    """numba loading a compiled function turns an interrupt into ``SystemError: ... returned
    a result with an exception set`` whose cause is the interrupt: the run must end KILLED."""
    try:
        try:
            raise tracking.Interrupted("signal 15")
        except tracking.Interrupted as err:
            raise SystemError("<function> returned a result with an exception set") from err
    except SystemError as wrapped:
        assert tracking.interrupted(wrapped)
    assert not tracking.interrupted(ValueError("a plain failure"))
    assert not tracking.interrupted(None)


def test_a_received_signal_ends_the_run_killed_whatever_it_became(tracking_store, monkeypatch):
    """The handler records the signal, so the run ends KILLED even when the interrupt
    reaches the job as an unrelated exception with no trace of it; and a process that was
    interrupted starts no further job (a sweep's worker picks no queued job after Ctrl-C)."""
    cfg = app.compose_job(["experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/orvm"])
    module = __import__("experiments.fig_3_1", fromlist=["run"])
    before = signal.getsignal(signal.SIGINT)  # (SIG_IGN when the tests run in the background)

    def interrupted_inside_an_extension(cfg, run):
        run.log_metrics(0, {"partial": 1.0})
        try:
            signal.getsignal(signal.SIGTERM)(signal.SIGTERM, None)  # the job's own handler
        except tracking.Interrupted:
            raise SystemError("<function> returned a result with an exception set") from None

    monkeypatch.setattr(module, "run", interrupted_inside_an_extension)
    with pytest.raises(tracking.Interrupted) as raised:  # the command ends as interrupted
        app.run_job(cfg)
    assert isinstance(raised.value.__cause__, SystemError)
    (run,) = job_runs(tracking_store, "fig-3.1")
    assert run.info.status == "KILLED"
    assert run.data.metrics == {"partial": 1.0}  # what it logged before is kept
    other = app.compose_job(["experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/orvm", "seed=1"])
    with pytest.raises(tracking.Interrupted):
        app.run_job(other)
    assert len(job_runs(tracking_store, "fig-3.1")) == 1  # no run for the refused job
    assert signal.getsignal(signal.SIGINT) is before  # handlers restored


def test_an_interrupt_python_drops_stops_the_job_at_its_next_metrics(tracking_store, monkeypatch, capsys):
    """An interrupt raised where Python can only print and drop it (a ctypes callback of
    numba's compiler, a ``__del__``): the job stops at its next metrics, its run KILLED,
    and the dropped exception's traceback is kept off the terminal."""
    cfg = app.compose_job(["experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/orvm"])
    module = __import__("experiments.fig_3_1", fromlist=["run"])
    steps = []

    class DropsItsException:
        def __del__(self):
            signal.getsignal(signal.SIGINT)(signal.SIGINT, None)  # the job's own handler

    def swallowed(cfg, run):
        DropsItsException()  # Python prints "Exception ignored in ..." and goes on
        for step in range(3):
            steps.append(step)
            run.log_metrics(step, {"x": 1.0})

    monkeypatch.setattr(module, "run", swallowed)
    with pytest.raises(tracking.Interrupted):
        app.run_job(cfg)
    assert steps == [0]
    (run,) = job_runs(tracking_store, "fig-3.1")
    assert run.info.status == "KILLED"
    assert "Exception ignored" not in capsys.readouterr().err


# --------------------------------------------------------------------------------------
# Ctrl-C on a parallel sweep
# --------------------------------------------------------------------------------------
def test_ctrl_c_on_a_joblib_sweep_leaves_no_run_running_and_names_the_killed_jobs(tmp_path):
    """A terminal's Ctrl-C reaches the whole process group: the parent and its joblib
    workers (which joblib kills outright once the parent sees the interrupt)."""
    uri = store_uri(tmp_path)
    args = [sys.executable, "-m", "sbrl", "-m", "experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/orvm",
            "seed=0,1,2,3", "reading=primary", "data.n_samples=200000", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2",
            f"hydra.sweep.dir={tmp_path / 'sweep'}"]
    process = subprocess.Popen(args, env=_env(uri), cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               start_new_session=True, text=True)
    try:
        deadline = time.time() + 180
        while not (tmp_path / "sweep" / ".sbrl" / "sweep.json").exists():  # the store is ready
            assert process.poll() is None and time.time() < deadline, process.communicate()[1][-2000:]
            time.sleep(0.2)
        running = _two_jobs_logging(process, uri, deadline)
        os.killpg(process.pid, signal.SIGINT)
        out, err = process.communicate(timeout=90)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert process.returncode == 128 + signal.SIGINT
    runs = job_runs(uri, "fig-3.1")
    assert [r for r in runs if r.info.status == "RUNNING"] == []
    killed = {r.data.tags["sbrl.seed"] for r in runs if r.info.status == "KILLED"}
    assert killed == {r.data.tags["sbrl.seed"] for r in running}
    for seed in killed:
        assert f"KILLED fig-3.1 orvm seed={seed} data.n_samples=200000" in err
    assert "run the same command again" in err
    assert "Traceback" not in err and "leaked semaphore" not in err, err


def _two_jobs_logging(process, uri: str, deadline: float) -> list:
    """Wait until two of the sweep's fig-3.1 runs are RUNNING and have logged metrics (the
    sweep still alive, before ``deadline``); returns those two runs."""
    while True:
        assert process.poll() is None and time.time() < deadline, process.communicate()[1][-2000:]
        running = [r for r in job_runs(uri, "fig-3.1") if r.info.status == "RUNNING" and r.data.metrics]
        if len(running) == 2:
            return running
        time.sleep(0.5)


def test_a_worker_killed_outright_ends_the_sweep_with_its_jobs_killed_and_the_resume_line(tmp_path):
    """SIGKILL of one joblib worker (what the out-of-memory killer does): loky fails every job
    of the sweep, so the other running job ends its run KILLED with its metrics flushed before
    loky kills its worker; the command names both jobs, says how to resume, no traceback."""
    uri = store_uri(tmp_path)
    args = [sys.executable, "-m", "sbrl", "-m", "experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/orvm",
            "seed=0,1,2", "reading=primary", "data.n_samples=200000", "hydra/launcher=joblib",
            "hydra.launcher.n_jobs=2", f"hydra.sweep.dir={tmp_path / 'sweep'}"]
    process = subprocess.Popen(args, env=_env(uri), cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               start_new_session=True, text=True)
    try:
        deadline = time.time() + 180
        running = _two_jobs_logging(process, uri, deadline)
        victim, survivor = running
        os.kill(tracking.run_pid(victim), signal.SIGKILL)
        out, err = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert process.returncode == 1
    assert "Traceback" not in err and "TerminatedWorkerError" not in err and "leaked semaphore" not in err, err
    runs = {r.info.run_id: r for r in job_runs(uri, "fig-3.1")}
    assert [r for r in runs.values() if r.info.status == "RUNNING"] == []
    assert runs[victim.info.run_id].info.status == runs[survivor.info.run_id].info.status == "KILLED"
    assert runs[survivor.info.run_id].data.metrics  # flushed when it closed its run
    lines = [line for line in err.splitlines() if line.startswith("KILLED ")]
    assert sorted(lines) == sorted([
        f"KILLED {victim.data.tags['sbrl.job']} (its worker process died: SIGKILL(-9), as the out-of-memory killer does)",
        f"KILLED {survivor.data.tags['sbrl.job']} (stopped because a worker died; its metrics are kept)"])
    assert "1 of the sweep's 3 jobs did not start" in err
    assert "to resume, run the same command again" in err and "seed=0,1,2" in err


# --------------------------------------------------------------------------------------
# What the terminal shows; skipping
# --------------------------------------------------------------------------------------
def test_one_line_per_job_with_its_overrides_and_the_detail_in_the_log_file(tmp_path, monkeypatch):
    uri = store_uri(tmp_path)
    sweep = ["-m", "experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/borvm", "seed=0", "reading=primary",
             "fa.buffer_size=5,10"]
    first = run_cli(sweep, uri, tmp_path)
    assert first.returncode == 0, first.stderr[-2000:]
    assert "start    fig-3.1 borvm seed=0 fa.buffer_size=5 (job 1/2)" in first.stdout
    assert "finished fig-3.1 borvm seed=0 fa.buffer_size=10 (job 2/2) in " in first.stdout
    assert "RMS" not in first.stdout  # the experiment's INFO detail ...
    log_files = sorted((tmp_path / "hydra-sweep").glob("*/app.log"))
    assert len(log_files) == 2 and all("RMS" in f.read_text() for f in log_files)  # ... is in the log files
    second = run_cli(sweep, uri, tmp_path)
    assert second.returncode == 0, second.stderr[-2000:]
    assert "skip     fig-3.1 borvm seed=0 fa.buffer_size=10 (job 2/2): already FINISHED" in second.stdout
    assert "fig-3.1 sweep done" in second.stdout and "2 skipped" in second.stdout
    monkeypatch.setenv("SBRL_VERBOSE", "1")
    verbose = run_cli(["experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/borvm", "seed=1"], uri, tmp_path)
    assert verbose.returncode == 0, verbose.stderr[-2000:]
    assert "RMS" in verbose.stdout


def test_a_sweep_on_a_terminal_shows_its_progress(tmp_path):
    uri = store_uri(tmp_path)
    master, slave = pty.openpty()
    args = [sys.executable, "-m", "sbrl", "-m", "experiment=fig_6_2", "profile=smoke", "arm=fig_6_2/frvm", "seed=0,1",
            f"hydra.sweep.dir={tmp_path / 'sweep'}"]
    process = subprocess.Popen(args, env=_env(uri), cwd=tmp_path, stdout=subprocess.PIPE, stderr=slave)
    os.close(slave)
    terminal = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the job closed the terminal
            break
        if not chunk:
            break
        terminal += chunk
    os.close(master)
    assert process.wait(timeout=300) == 0
    assert "fig-6.2 sweep: 2/2 done" in terminal.decode(errors="replace")


def test_a_job_its_sweep_found_finished_is_skipped_without_the_store(tmp_path, monkeypatch, caplog):
    """The sweep's parent wrote the FINISHED config hashes (one query); its jobs skip on
    them before they open the store or import their experiment."""
    cfg = app.compose_job(["experiment=fig_6_2", "profile=smoke", "seed=0"])
    sweep = progress.Sweep(tmp_path, "sweep-id", "fig-6.2", total=3, parallel=1, started=time.time(),
                           finished=[tracking.config_hash(cfg)])
    sweep.write()
    monkeypatch.setattr(progress.Job, "from_hydra", classmethod(
        lambda cls, cfg, overrides=(): cls(cfg, overrides, num=1, sweep=progress.Sweep.read(tmp_path))))

    def no_store():
        raise AssertionError("the store was opened")

    monkeypatch.setattr(tracking, "client", no_store)
    with caplog.at_level(logging.INFO, logger="sbrl.progress"):
        assert app.run_job(cfg, ["seed=0"], hydra_job=True) is None
    assert "skip     fig-6.2 frvm seed=0 (job 2/3): already FINISHED" in caplog.text
    assert [e["event"] for e in sweep.events()] == ["skipped"]
    forced = app.compose_job(["experiment=fig_6_2", "profile=smoke", "seed=0", "force=true"])
    with pytest.raises(AssertionError, match="the store was opened"):
        app.run_job(forced, ["seed=0", "force=true"], hydra_job=True)


def test_a_failing_job_prints_one_line_and_keeps_its_traceback_in_the_log(tracking_store, monkeypatch, caplog):
    cfg = app.compose_job(["experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/orvm"])
    module = __import__("experiments.fig_3_1", fromlist=["run"])

    def broken(cfg, run):
        raise RuntimeError("boom")

    monkeypatch.setattr(module, "run", broken)
    console = progress.ConsoleFilter(verbose=False)
    with caplog.at_level(logging.INFO), pytest.raises(RuntimeError):
        app.run_job(cfg)
    shown = [r.getMessage() for r in caplog.records if console.filter(r)]
    assert len(shown) == 2, shown  # start and FAILED
    assert shown[1].startswith("FAILED   fig-3.1 orvm seed=0 after ") and "RuntimeError: boom" in shown[1]
    assert any("Traceback" in r.getMessage() for r in caplog.records if not console.filter(r))
