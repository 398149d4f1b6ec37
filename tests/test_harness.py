"""The harness end to end: configs, MLflow runs, sweeps, resume, interruption, reports, UI.

Every test uses its own temporary MLflow store; the experiments run at ``profile=smoke``.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import urllib.request
from pathlib import Path

import pandas as pd
import pytest

from conftest import REPO, job_runs, run_cli, store_uri
from sbrl import app, tracking

EXPERIMENTS = sorted(p.stem for p in (REPO / "conf" / "experiment").glob("*.yaml"))


def arms_of(experiment: str):
    """The arm options an experiment sweeps over (its hydra.sweeper.params)."""
    cfg = app.compose_job([f"experiment={experiment}", "profile=smoke"], return_hydra_config=True)
    return str(cfg.hydra.sweeper.params.arm).split(",")


def run_smoke(experiment: str, arm: str, seed: int = 0, *extra: str):
    """Run one smoke job; a figure that analyses another's trained agents (``source``) gets
    the source's job of the same arm and seed first."""
    cfg = app.compose_job([f"experiment={experiment}", "profile=smoke", f"arm={arm}", f"seed={seed}", *extra])
    if cfg.source and tracking.find_job_run(str(cfg.source), str(cfg.arm), seed, "smoke", str(cfg.reading)) is None:
        source = str(cfg.source).replace("-", "_").replace(".", "_")
        run_smoke(source, f"{source}/{cfg.arm}", seed, f"reading={cfg.reading}")
    return cfg, app.run_job(cfg)


# Bad input on the command line (one-line errors, no run): tests/test_cli.py.


def test_compose_resolves_the_profile_scale():
    paper = app.compose_job(["experiment=fig_3_1"])
    smoke = app.compose_job(["experiment=fig_3_1", "profile=smoke"])
    assert paper.data.n_samples == 100  # the dissertation's 100 samples
    assert smoke.data.n_samples < paper.data.n_samples
    assert paper.fa == smoke.fa  # profiles change counts only


# --------------------------------------------------------------------------------------
# Every experiment config runs at smoke scale and logs a FINISHED run with metrics
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_smoke_run_of_every_experiment_and_arm(experiment, tracking_store):
    for arm in arms_of(experiment):
        cfg, run_id = run_smoke(experiment, arm)
        run = tracking.client().get_run(run_id)
        assert run.info.status == "FINISHED"
        assert run.data.metrics, f"{experiment}/{arm} logged no metrics"
        assert run.data.tags[tracking.TAG_ARM] == str(cfg.arm)
        assert run.data.tags[tracking.TAG_FIGURE] == str(cfg.figure)
        assert run.data.params["seed"] == "0"


def test_same_seed_same_numbers(tracking_store):
    cfg = app.compose_job(["experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/borvm", "seed=3"])
    first = tracking.client().get_run(app.run_job(cfg)).data.metrics
    second_cfg = app.compose_job(["experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/borvm", "seed=3", "force=true"])
    second = tracking.client().get_run(app.run_job(second_cfg)).data.metrics
    assert first == second
    other = app.compose_job(["experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/borvm", "seed=4"])
    assert tracking.client().get_run(app.run_job(other)).data.metrics != first


# --------------------------------------------------------------------------------------
# Parallel sweeps, resume
# --------------------------------------------------------------------------------------
def test_joblib_sweep_then_resume_adds_nothing(tmp_path):
    uri = store_uri(tmp_path)
    sweep = ["-m", "experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/orvm,fig_3_1/borvm", "seed=0,1",
             "reading=primary,guard_loose", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2"]
    first = run_cli(sweep, uri, tmp_path)
    assert first.returncode == 0, first.stderr[-2000:]
    runs = job_runs(uri, "fig-3.1")
    assert len(runs) == 8 and {r.info.status for r in runs} == {"FINISHED"}
    assert {(r.data.tags["sbrl.arm"], r.data.tags["sbrl.seed"], r.data.tags["sbrl.reading"]) for r in runs} == {
        (arm, seed, reading) for arm in ("orvm", "borvm") for seed in ("0", "1") for reading in ("primary", "guard_loose")}
    guarded = {r.data.params["fa.max_cosine"] for r in runs if r.data.tags["sbrl.reading"] == "guard_loose"}
    assert guarded == {"0.99"}
    second = run_cli(sweep, uri, tmp_path)
    assert second.returncode == 0, second.stderr[-2000:]
    assert len(job_runs(uri, "fig-3.1")) == 8
    assert "skip" in second.stdout + second.stderr


def test_jobs_started_together_on_a_fresh_store_all_finish(tmp_path):
    """Independent processes (not one sweep) racing to create a new store's tables."""
    uri = store_uri(tmp_path)
    env = dict(os.environ, MLFLOW_TRACKING_URI=uri)
    procs = [subprocess.Popen([sys.executable, "-m", "sbrl", "experiment=fig_6_2", "profile=smoke", f"seed={seed}",
                               f"hydra.run.dir={tmp_path / f'run-{seed}'}"], env=env, cwd=tmp_path,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for seed in (0, 1, 2)]
    for p in procs:
        assert p.wait(timeout=300) == 0, p.stderr.read().decode()[-2000:]
    runs = job_runs(uri, "fig-6.2")
    assert sorted(r.data.tags["sbrl.seed"] for r in runs) == ["0", "1", "2"]
    assert {r.info.status for r in runs} == {"FINISHED"}


# --------------------------------------------------------------------------------------
# Failed jobs (interrupted, killed and skipped ones, Ctrl-C on sweeps: tests/test_interrupts.py)
# --------------------------------------------------------------------------------------
def test_failing_job_ends_failed(tracking_store, monkeypatch):
    cfg = app.compose_job(["experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/orvm"])
    module = __import__("experiments.fig_3_1", fromlist=["run"])

    def broken(cfg, run):
        run.log_metrics(0, {"partial": 1.0})
        raise RuntimeError("boom")

    monkeypatch.setattr(module, "run", broken)
    with pytest.raises(RuntimeError):
        app.run_job(cfg)
    (run,) = job_runs(tracking_store, "fig-3.1")
    assert run.info.status == "FAILED"
    assert run.data.metrics == {"partial": 1.0}  # what it logged before failing is kept
    error = tracking.client().download_artifacts(run.info.run_id, "error.txt", str(tracking_store_dir(tracking_store)))
    assert "RuntimeError: boom" in Path(error).read_text()


# --------------------------------------------------------------------------------------
# Reports and the MLflow UI
# --------------------------------------------------------------------------------------
def smoke_store(directory: Path, experiments) -> str:
    """A store in ``directory`` with a tiny sweep (every arm, seeds 0 and 1) of each of the
    ``experiments``, under the primary reading and the first other reading the experiment
    sweeps (jobs it leaves alone are skipped); returns its URI."""
    uri = store_uri(directory)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MLFLOW_TRACKING_URI", uri)
        for experiment in experiments:
            for reading in app.readings_of(experiment)[:2]:
                for arm in arms_of(experiment):
                    for seed in (0, 1):
                        run_smoke(experiment, arm, seed, f"reading={reading}")
    return uri


@pytest.fixture(scope="module")
def filled_store(tmp_path_factory):
    """A store with a tiny sweep (every arm, 2 seeds) of every experiment."""
    return smoke_store(tmp_path_factory.mktemp("store"), EXPERIMENTS)


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_report_renders_every_claim(experiment, filled_store, tmp_path, monkeypatch):
    from sbrl import report

    monkeypatch.setenv("MLFLOW_TRACKING_URI", filled_store)
    module = __import__(f"experiments.{experiment}", fromlist=["CLAIMS"])
    figure = str(app.compose_job([f"experiment={experiment}"]).figure)
    target = report.render(figure, profile="smoke", out_dir=tmp_path)
    for name in ("figure.png", "data.csv", "claims.csv", "README.md"):
        assert (target / name).stat().st_size > 0
    claims = pd.read_csv(target / "claims.csv")
    assert list(claims.columns) == report.CLAIM_COLUMNS
    assert set(claims.claim_id) == set(module.CLAIMS)
    # every claim under every reading the figure's runs have, one primary row each
    if module.CLAIMS:  # (fig-4.9 has no claim of its own)
        # table-4.1 also renders the readings of the fig-4.3 runs it reads
        read = getattr(module, "readings_read", lambda profile: [])("smoke")
        assert set(claims.reading) == set(app.readings_of(experiment)[:2]) | set(read)
        assert (claims[claims.primary.astype(bool)].groupby("claim_id").size() == 1).all()
    # each row decided by its statistic's interval against the catalogue's threshold
    decided = claims[claims.verdict != "undecided"]
    assert set(decided.verdict) <= {"holds", "fails", "inconclusive"} and len(decided) == len(claims)
    assert decided[["value", "ci_low", "ci_high"]].notna().all().all()
    assert (decided.ci_low <= decided.value + 1e-12).all() and (decided.value <= decided.ci_high + 1e-12).all()
    assert set(claims.scale) <= {"smoke"}  # (fig-4.9 has no claim of its own)
    assert not pd.read_csv(target / "data.csv").empty
    readme = (target / "README.md").read_text()
    assert "Scale: **smoke**" in readme and "Notes on the paper runs" not in readme
    paper_notes = getattr(module, "PAPER_NOTES", "")
    assert not paper_notes or paper_notes.strip() not in readme  # hand-written paper notes: paper reports only
    assert f"`python -m sbrl.report {figure} --profile smoke --out " in readme
    index = (tmp_path / "README.md").read_text()
    assert all(cid in index for cid in module.CLAIMS)
    reports = tracking.client().search_runs(
        [tracking.client().get_experiment_by_name(figure).experiment_id],
        filter_string="tags.`sbrl.kind` = 'report'")
    assert reports and reports[0].info.status == "FINISHED"


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_the_notes_type_no_number_by_hand(experiment, filled_store, monkeypatch):
    """Every number of a report's notes is a format field's (computed from the runs or the
    code) or part of a labelled hand-written quote (sbrl.report.notes)."""
    import matplotlib.pyplot as plt

    from sbrl import report
    from sbrl.report.notes import experiment_sources, typed_numbers

    monkeypatch.setenv("MLFLOW_TRACKING_URI", filled_store)
    module = __import__(f"experiments.{experiment}", fromlist=["report"])
    figure = str(app.compose_job([f"experiment={experiment}"]).figure)
    rendered = module.report(report.load_runs(figure, "smoke").under(report.PRIMARY))
    plt.close(rendered.figure)
    assert typed_numbers(rendered.notes or "", experiment_sources()) == []


def tracking_store_dir(uri: str) -> Path:
    return Path(uri[len("sqlite:///"):]).parent


def test_mlflow_server_shows_the_experiment_and_runs(filled_store, tmp_path):
    from test_cluster import KIND_ML, KIND_TAG, mlflow_server

    with mlflow_server(filled_store, tmp_path) as url:
        base = f"{url}/api/2.0/mlflow"
        with urllib.request.urlopen(f"{base}/experiments/get-by-name?experiment_name=fig-3.1", timeout=10) as r:
            experiment = json.load(r)["experiment"]
        assert experiment["name"] == "fig-3.1"
        # a machine-learning experiment: MLflow 3 UIs that read the tag open its runs table
        tags = {tag["key"]: tag["value"] for tag in experiment.get("tags", [])}
        assert tags.get(KIND_TAG) == KIND_ML, tags
        body = json.dumps({"experiment_ids": [experiment["experiment_id"]], "max_results": 100,
                           "filter": "tags.`sbrl.kind` = 'job'"}).encode()
        request = urllib.request.Request(f"{base}/runs/search", data=body,
                                         headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(request, timeout=10) as r:
            runs = json.load(r)["runs"]
        assert len(runs) == 2 * len(arms_of("fig_3_1")) * len(app.readings_of("fig_3_1")[:2])  # seeds × arms × readings
        assert all(run["info"]["status"] == "FINISHED" for run in runs)
        names = {run["info"]["run_name"] for run in runs}
        assert "borvm·seed0" in names


def test_the_runs_commit_is_dirty_for_code_changes_not_for_rendered_reports(tmp_path, monkeypatch):
    """`make reproduce-…` renders reports/ between figures; the next figure's runs must still
    name a clean commit, while an edit of the code marks them -dirty."""
    def git(*args):
        subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=tmp_path, check=True,
                       capture_output=True)

    (tmp_path / "reports").mkdir()
    (tmp_path / "code.py").write_text("x = 1\n")
    (tmp_path / "reports" / "README.md").write_text("old\n")
    git("init", "-q")
    git("add", ".")
    git("commit", "-qm", "start")
    monkeypatch.setattr(tracking, "REPO_ROOT", tmp_path)
    clean = tracking.git_commit()
    assert len(clean) == 40 and not clean.endswith("-dirty")
    (tmp_path / "reports" / "README.md").write_text("re-rendered\n")
    assert tracking.git_commit() == clean
    (tmp_path / "code.py").write_text("x = 2\n")
    assert tracking.git_commit() == clean + "-dirty"


def test_make_help_lists_every_target_with_one_line():
    """``make help``: one line per target of the Makefile's .PHONY list (its ``## `` comment);
    ``make`` alone still builds the venv (its first target is setup)."""
    result = subprocess.run(["make", "--no-print-directory", "help"], cwd=REPO, capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    makefile = (REPO / "Makefile").read_text()
    phony = next(line for line in makefile.splitlines() if line.startswith(".PHONY:")).split()[1:]
    described = {line.split()[0]: line for line in result.stdout.splitlines()[1:] if line.startswith("  ")}
    for target in phony:
        assert target in described and len(described[target].split()) > 1, target
    assert "reproduce-FIGURE" in described and "fig-3.1" in result.stdout
    assert re.search(r"^([a-z][\w.%-]*):(?!=)", makefile, re.M).group(1) == "setup"  # the default goal


# --------------------------------------------------------------------------------------
# The dissertation's iteration cap: recorded per fit, not warned about
# --------------------------------------------------------------------------------------
def _run_recording_warnings(overrides):
    """Run one job; no ConvergenceWarning may reach the terminal (here: be issued at all)."""
    import warnings

    from sklearn.exceptions import ConvergenceWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run_id = app.run_job(app.compose_job(overrides))
    assert not [w for w in caught if issubclass(w.category, ConvergenceWarning)], [str(w.message) for w in caught]
    return tracking.client().get_run(run_id)


def test_fig_3_1_records_the_per_sample_fits_max_iter_stopped_instead_of_warning(tracking_store):
    """moRVM at smoke scale: some per-sample fits reach the text's 100 iterations."""
    run = _run_recording_warnings(["experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/morvm"])
    client = tracking.client()
    converged = {m.step: m.value for m in client.get_metric_history(run.info.run_id, "converged")}
    assert converged.keys() == {m.step for m in client.get_metric_history(run.info.run_id, "rms")}  # every sample
    assert 0.0 in converged.values() and set(converged.values()) <= {0.0, 1.0}
    assert run.data.metrics["unconverged_share"] > 0


def test_online_rvm_rl_counts_the_fits_max_iter_stopped_per_episode_instead_of_warning(tracking_store):
    run = _run_recording_warnings(["experiment=fig_3_3", "profile=smoke"])
    counts = [m.value for m in tracking.client().get_metric_history(run.info.run_id, "unconverged_fits")]
    assert counts and sum(counts) > 0 and all(c >= 0 for c in counts)


def test_the_library_estimator_still_warns_at_its_iteration_cap():
    """Used directly, as any scikit-learn estimator: the harness alone records instead."""
    import numpy as np
    from sklearn.exceptions import ConvergenceWarning

    from sbrl.fa import OnlineRVM

    X = np.linspace(-5, 5, 20)[:, None]
    with pytest.warns(ConvergenceWarning, match="max_iter=1"):
        OnlineRVM(max_iter=1).partial_fit(X, np.sinc(X[:, 0] / np.pi))
