"""The cluster path, on one machine: a sweep launched through hydra-submitit-launcher (each
job its own process, started by submitit, as on SLURM) logging to a real MLflow tracking
server over HTTP, then a report rendered from the server's runs.

The local executor (``hydra/launcher=submitit_local``) runs the same launcher code as
``hydra/launcher=slurm`` without a scheduler; the server is ``mlflow server`` on a free
loopback port with a temporary SQLite backend and ``--serve-artifacts``, so every artifact
goes up through the server (sbrl gives no artifact location for a non-SQLite tracking URI).

:func:`mlflow_server` is shared with tests/test_harness.py.
"""

from __future__ import annotations

import importlib.util
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Optional

import pandas as pd
import pytest

from conftest import job_runs, run_cli, store_uri

#: MLflow's experiment-kind tag and the value sbrl gives every figure's experiment.
KIND_TAG, KIND_ML = "mlflow.experimentKind", "custom_model_development"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def mlflow_server(backend_uri: str, workdir: Path, artifacts: Optional[Path] = None,
                  timeout: float = 90) -> Iterator[str]:
    """``mlflow server`` on a free loopback port, backed by ``backend_uri``; yields its URL
    once ``/health`` answers and stops it (its whole process group) on exit.

    With ``artifacts`` the server stores artifacts there and serves them
    (``--serve-artifacts``): clients upload and download through it. The server's job
    runner (8 huey consumers, unused here) is switched off to spare the test's cores.
    """
    port = free_port()
    cmd = [str(Path(sys.executable).parent / "mlflow"), "server", "--backend-store-uri", backend_uri,
           "--host", "127.0.0.1", "--port", str(port), "--workers", "1"]
    if artifacts is not None:
        cmd += ["--artifacts-destination", str(artifacts), "--serve-artifacts"]
    log_path = Path(workdir) / f"mlflow-server-{port}.log"
    env = dict(os.environ, MLFLOW_SERVER_ENABLE_JOB_EXECUTION="false")
    env.pop("MLFLOW_TRACKING_URI", None)
    with open(log_path, "w") as log:
        server = subprocess.Popen(cmd, cwd=workdir, env=env, stdout=log, stderr=subprocess.STDOUT,
                                  start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.time() + timeout
        while True:
            try:
                with urllib.request.urlopen(f"{url}/health", timeout=5) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            if server.poll() is not None or time.time() > deadline:
                raise AssertionError(f"mlflow server did not answer on {url} "
                                     f"(exit status {server.poll()}):\n{log_path.read_text()[-3000:]}")
            time.sleep(0.5)
        yield url
    finally:
        try:
            os.killpg(server.pid, signal.SIGTERM)  # the server, its uvicorn worker and any child
        except ProcessLookupError:
            pass
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(server.pid, signal.SIGKILL)
            server.wait(timeout=30)


@pytest.fixture
def tracking_server(tmp_path):
    """A fresh tracking server: SQLite backend and served artifacts in tmp_path."""
    artifacts = tmp_path / "server-artifacts"
    artifacts.mkdir()
    (tmp_path / "server").mkdir()
    with mlflow_server(store_uri(tmp_path / "server"), tmp_path, artifacts=artifacts) as url:
        yield url, artifacts


def installed(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:  # its parent package is missing
        return False


@pytest.mark.skipif(not installed("hydra_plugins.hydra_submitit_launcher"),
                    reason="hydra-submitit-launcher is not installed (pip install -e '.[cluster]')")
def test_submitit_sweep_logs_to_a_tracking_server_and_reports_from_it(tracking_server, tmp_path):
    from mlflow.tracking import MlflowClient

    import experiments.fig_3_1 as fig_3_1

    url, artifacts = tracking_server
    work = tmp_path / "work"
    work.mkdir()
    # fig-3.1's three arms, seed 0: three jobs, each in its own submitit process
    sweep = run_cli(["-m", "experiment=fig_3_1", "profile=smoke", "seed=0", "reading=primary",
                     "hydra/launcher=submitit_local"],
                    url, work, timeout=600)
    assert sweep.returncode == 0, sweep.stderr[-3000:]
    assert list((work / "hydra-sweep" / ".submitit").glob("*/*_result.pkl")), "submitit ran no job"

    client = MlflowClient(tracking_uri=url)
    exp = client.get_experiment_by_name("fig-3.1")
    assert exp.tags.get(KIND_TAG) == KIND_ML
    assert exp.artifact_location.startswith("mlflow-artifacts:"), exp.artifact_location  # the server's choice
    runs = job_runs(url, "fig-3.1")
    assert sorted(r.info.run_name for r in runs) == ["borvm·seed0", "morvm·seed0", "orvm·seed0"]
    assert [r.info.status for r in runs] == ["FINISHED"] * 3, [(r.info.run_name, r.info.status) for r in runs]
    assert len({r.data.tags["sbrl.pid"] for r in runs}) == 3  # one process per job
    for run in runs:
        names = {f.path for f in client.list_artifacts(run.info.run_id)}
        assert {"config.yaml", "overrides.yaml"} <= names, names
        assert any(n.endswith(".npz") for n in names), names
        # uploaded through the server: the files are in the server's artifact store
        stored = {p.name for p in artifacts.rglob("*") if run.info.run_id in p.parts}
        assert {"config.yaml", "overrides.yaml"} <= stored, stored
    assert not (work / "mlruns").exists() and not (work / "mlartifacts").exists()

    env = dict(os.environ, MLFLOW_TRACKING_URI=url, MPLBACKEND="Agg")
    out = tmp_path / "report"
    # one seed of the smoke profile's two: an incomplete primary reading, rendered on request
    report = subprocess.run([sys.executable, "-m", "sbrl.report", "fig-3.1", "--profile", "smoke", "--out", str(out),
                             "--allow-incomplete"], env=env, cwd=work, capture_output=True, text=True, timeout=180)
    assert report.returncode == 0, report.stderr[-3000:]
    claims = pd.read_csv(out / "fig-3.1" / "claims.csv")
    assert set(claims.claim_id) == set(fig_3_1.CLAIMS)
    assert set(claims.scale) == {"smoke"}
    reports = client.search_runs([exp.experiment_id], filter_string="tags.`sbrl.kind` = 'report'")
    assert [r.info.status for r in reports] == ["FINISHED"]
    assert any(f.path.endswith(".png") for f in client.list_artifacts(reports[0].info.run_id))
