"""Shared fixtures: every test that logs runs gets its own temporary MLflow store."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
os.environ.setdefault("MPLBACKEND", "Agg")


def store_uri(directory: Path) -> str:
    return f"sqlite:///{directory / 'mlflow.db'}"


@pytest.fixture
def tracking_store(tmp_path, monkeypatch):
    """A fresh, empty MLflow store for this test (MLFLOW_TRACKING_URI points at it)."""
    uri = store_uri(tmp_path)
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    return uri


def run_cli(args, uri: str, tmp_path: Path, timeout: float = 300, **kwargs):
    """``python -m sbrl ARGS`` against the store ``uri``, Hydra's output under tmp_path."""
    env = dict(os.environ, MLFLOW_TRACKING_URI=uri, MPLBACKEND="Agg")
    outputs = [f"hydra.run.dir={tmp_path / 'hydra-run'}", f"hydra.sweep.dir={tmp_path / 'hydra-sweep'}"]
    return subprocess.run([sys.executable, "-m", "sbrl", *args, *outputs], env=env, cwd=tmp_path,
                          capture_output=True, text=True, timeout=timeout, **kwargs)


def job_runs(uri: str, figure: str):
    """All job runs of a figure's experiment in the store (empty list if none)."""
    from sbrl import tracking

    client = tracking.client(uri)  # (its first open of a new store waits for a job creating the tables)
    exp = client.get_experiment_by_name(figure)
    if exp is None:
        return []
    return client.search_runs([exp.experiment_id], filter_string="tags.`sbrl.kind` = 'job'", max_results=1000)
