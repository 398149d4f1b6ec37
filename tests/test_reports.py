"""Where reports go and what they say: ``reports/`` only ever receives paper-scale reports.

- a figure with no FINISHED paper runs is not rendered: its committed report (and the
  index) stay byte-identical, and one line says so;
- smoke reports go to ``outputs/smoke-reports/`` (never into ``reports/``) and carry no
  hand-written paper notes; their notes state the counts of the runs they show;
- with both paper and smoke runs in the store, the paper ones are rendered.

One module-scoped store holds the smoke runs of fig-4.3 (a few seconds); the "paper" runs
of the last test are copies of them, retagged, in a copy of that store.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd
import pytest

from conftest import REPO, store_uri
from sbrl import app, report, tracking
from sbrl.report.__main__ import main
from test_harness import smoke_store as fill_smoke_store

FIGURE, EXPERIMENT = "fig-4.3", "fig_4_3"


@pytest.fixture(scope="module")
def smoke_store(tmp_path_factory):
    """A store with the smoke runs (every arm, 2 seeds) of fig-4.3 only."""
    return fill_smoke_store(tmp_path_factory.mktemp("smoke-store"), [EXPERIMENT])


@pytest.fixture
def dirs(tmp_path, monkeypatch):
    """A copy of the committed reports/ as the paper reports directory, and an empty smoke one."""
    reports = tmp_path / "reports"
    shutil.copytree(REPO / "reports", reports)
    smoke = tmp_path / "outputs" / "smoke-reports"
    monkeypatch.setattr(report, "REPORTS_DIR", reports)
    monkeypatch.setattr(report, "SMOKE_REPORTS_DIR", smoke)
    return reports, smoke


def snapshot(directory: Path) -> dict:
    return {p.relative_to(directory): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


def stderr_lines(capsys) -> list:
    return [line for line in capsys.readouterr().err.splitlines() if line.startswith("sbrl.report:")]


def test_no_paper_runs_leaves_the_committed_report_alone(smoke_store, dirs, monkeypatch, capsys):
    reports, smoke = dirs
    monkeypatch.setenv("MLFLOW_TRACKING_URI", smoke_store)
    before = snapshot(reports)
    assert main([FIGURE, "--no-mlflow"]) == 0
    lines = stderr_lines(capsys)
    assert lines == [f"sbrl.report: {FIGURE}: no FINISHED paper runs in {smoke_store}; {reports / FIGURE} left as "
                     f"committed (render its smoke runs with --profile smoke, into {report._shown(smoke)}/)"]
    # `make report`: every figure, none with paper runs
    assert main(["--all", "--profile", "paper", "--no-mlflow"]) == 0
    assert len(stderr_lines(capsys)) == len(report.experiment_modules())
    # an explicit --out holding a committed report: the same
    assert main([FIGURE, "--out", str(reports), "--no-mlflow"]) == 0
    assert "left as committed" in stderr_lines(capsys)[0]
    assert snapshot(reports) == before
    assert not smoke.exists()
    with pytest.raises(report.NoRuns):
        report.render(FIGURE, out_dir=reports, log_to_mlflow=False)
    assert snapshot(reports) == before


def test_smoke_render_goes_to_the_smoke_dir_without_paper_notes(smoke_store, dirs, monkeypatch, capsys):
    from experiments import fig_4_3

    reports, smoke = dirs
    monkeypatch.setenv("MLFLOW_TRACKING_URI", smoke_store)
    before = snapshot(reports)
    assert main([FIGURE, "--profile", "smoke", "--no-mlflow"]) == 0
    assert snapshot(reports) == before
    assert pd.read_csv(smoke / FIGURE / "claims.csv")["scale"].eq("smoke").all()
    readme = (smoke / FIGURE / "README.md").read_text()
    assert "Scale: **smoke**, 6 runs" in readme
    assert "Notes on the paper runs" not in readme
    for line in fig_4_3.PAPER_NOTES.splitlines()[:3]:
        assert line.strip() not in readme
    assert "Re-render: `python -m sbrl.report fig-4.3 --profile smoke`." in readme
    # the notes state the counts of these runs, from their params
    cfg = app.compose_job([f"experiment={EXPERIMENT}", "profile=smoke"])
    n, samples = int(cfg.agent.n_minibatches), int(cfg.agent.samples_per_minibatch)
    assert f"RVM-RL {n}, NN (fitted Q) {n}, GPTD {n}, of {samples} samples" in readme
    assert f"over the last {n} minibatches" in readme and "last 10 minibatches" not in readme
    index = (smoke / "README.md").read_text()
    assert "smoke scale" in index and "| smoke | 6 |" in index
    assert "| paper |" not in index


def test_smoke_into_paper_reports_is_refused(smoke_store, dirs, tmp_path, monkeypatch, capsys):
    reports, smoke = dirs
    monkeypatch.setenv("MLFLOW_TRACKING_URI", smoke_store)
    before = snapshot(reports)
    assert main([FIGURE, "--profile", "smoke", "--out", str(reports)]) == 2
    [line] = stderr_lines(capsys)
    assert line.startswith("sbrl.report: error: --profile smoke cannot write into") and "smoke-reports" in line
    # any directory that holds a paper-scale report, not only reports/
    other = tmp_path / "elsewhere"
    shutil.copytree(reports / "fig-6.2", other / "fig-6.2")
    assert main([FIGURE, "--profile", "smoke", "--out", str(other)]) == 2
    assert "fig-6.2" in stderr_lines(capsys)[0]
    with pytest.raises(report.OutDirRefused):
        report.render(FIGURE, profile="smoke", out_dir=reports, log_to_mlflow=False)
    assert snapshot(reports) == before
    assert not (other / FIGURE).exists()


def add_paper_copies(uri: str, figure: str) -> int:
    """Copy every smoke job run of ``figure`` as a FINISHED paper run (tags, params, metric
    histories; no artifacts), its config hash that of the paper config of its arm, reading
    and seed (so that a report takes it for a run of that config). Returns the number of
    runs copied."""
    from mlflow.entities import Metric, Param
    from mlflow.tracking import MlflowClient

    from sbrl.report.selection import Expected

    paper = Expected(report.experiment_of(figure), "paper")

    client = MlflowClient(tracking_uri=uri)
    exp = client.get_experiment_by_name(figure)
    runs = client.search_runs([exp.experiment_id], max_results=1000,
                              filter_string="tags.`sbrl.kind` = 'job' and tags.`sbrl.profile` = 'smoke'")
    for run in runs:
        tags = {k: v for k, v in run.data.tags.items() if k.startswith("sbrl.")}
        tags[tracking.TAG_PROFILE] = "paper"
        tags[tracking.TAG_CONFIG_HASH] = tracking.config_hash(
            paper.config(tags[tracking.TAG_ARM], tags[tracking.TAG_READING], int(tags[tracking.TAG_SEED])))
        copy = client.create_run(exp.experiment_id, tags=tags, run_name=run.info.run_name)
        metrics = [Metric(key, m.value, m.timestamp, m.step)
                   for key in run.data.metrics for m in client.get_metric_history(run.info.run_id, key)]
        params = [Param(k, v) for k, v in run.data.params.items()]
        for i in range(0, len(params), 100):  # log_batch takes at most 100 params, 1000 metrics
            client.log_batch(copy.info.run_id, params=params[i:i + 100])
        for i in range(0, len(metrics), 1000):
            client.log_batch(copy.info.run_id, metrics=metrics[i:i + 1000])
        client.set_tag(copy.info.run_id, "sbrl.test.copied_from", run.info.run_id)
        client.set_terminated(copy.info.run_id, "FINISHED")
    return len(runs)


def test_paper_runs_are_used_when_both_exist(smoke_store, dirs, tmp_path, monkeypatch, capsys):
    from experiments import fig_4_3

    reports, smoke = dirs
    store = tmp_path / "store"
    shutil.copytree(Path(smoke_store[len("sqlite:///"):]).parent, store)
    uri = store_uri(store)
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    n_paper = add_paper_copies(uri, FIGURE)
    # a stray smoke report in the paper directory must not reach its index
    stray = reports / "fig-9.9"
    stray.mkdir()
    report.claims_frame([report.Claim("C-9.9-stray", "x", "y")], "smoke", 2).to_csv(stray / "claims.csv",
                                                                                         index=False)
    before = snapshot(reports)

    # the copies are 2 seeds per arm, the text's paper count is 10: an incomplete primary
    # reading is not rendered over the committed report (a one-line note, not an error) ...
    assert main([FIGURE, "--no-mlflow"]) == 0
    [line] = stderr_lines(capsys)
    assert "primary reading's paper runs" in line and "incomplete" in line and "rvm 2 of 10" in line
    assert "left as committed" in line
    assert snapshot(reports) == before
    with pytest.raises(report.IncompleteRuns):
        report.render(FIGURE, log_to_mlflow=False)
    # ... unless asked for, and then the report says so
    assert main([FIGURE, "--no-mlflow", "--allow-incomplete"]) == 0
    claims = pd.read_csv(reports / FIGURE / "claims.csv")
    # the primary reading's runs (the copies of the smoke store's other reading are its RVM-RL runs)
    n_primary = len(report.load_runs(FIGURE, "paper").under(report.PRIMARY))
    assert 0 < n_primary < n_paper
    assert claims["scale"].eq("paper").all() and claims[claims.primary]["runs"].eq(n_primary).all()
    readme = (reports / FIGURE / "README.md").read_text()
    assert f"Scale: **paper**, {n_primary} runs" in readme
    assert "**Incomplete**: the primary reading lacks runs of the text's count (runs per arm: rvm 2 of 10" in readme
    # the hand-written notes, under a line naming the runs they were written for and the rendered ones
    assert "## Notes on the paper runs" in readme
    assert f"Written by hand for {fig_4_3.PAPER_NOTES_RUNS}" in readme
    assert f"{n_primary} paper runs" in readme.split("## Notes on the paper runs")[1]
    assert fig_4_3.PAPER_NOTES.splitlines()[0].strip() in readme
    assert "Claim definitions: [CATALOGUE.md](../../CATALOGUE.md)." in readme
    assert "Re-render: `python -m sbrl.report fig-4.3 --allow-incomplete`." in readme
    index = (reports / "README.md").read_text()
    assert "[CATALOGUE.md](../CATALOGUE.md)" in index and "C-9.9-stray" not in index
    assert f"| paper | {n_primary} |" in index and "| smoke |" not in index
    # the other figures' committed claims are carried over unchanged (each row of a claims.csv
    # from before readings existed becomes a primary-reading row)
    old_index = before[Path("README.md")].decode()
    old_rows = [r for r in old_index.splitlines() if r.startswith("| [") and not r.startswith(f"| [{FIGURE}]")]
    if "| reading |" not in old_index:  # (figure, claim, dissertation, measured, verdict, scale, runs)
        old_rows = [" | ".join((p := r.split(" | "))[:2] + ["**primary**"] + p[2:4] + [""] + p[4:]) for r in old_rows]
    assert old_rows and all(r in index.splitlines() for r in old_rows)
    # (the index, README.md and overview.png, is rewritten from every figure's claims.csv)
    assert snapshot(reports)[Path("overview.png")] != before[Path("overview.png")]
    unchanged = {k: v for k, v in before.items() if k.parts[0] not in (FIGURE, "README.md", "overview.png")}
    assert {k: v for k, v in snapshot(reports).items() if k in unchanged} == unchanged

    # the smoke runs still render, as smoke, to the smoke directory
    assert main([FIGURE, "--profile", "smoke", "--no-mlflow"]) == 0
    assert pd.read_csv(smoke / FIGURE / "claims.csv")["scale"].eq("smoke").all()
    assert pd.read_csv(reports / FIGURE / "claims.csv")["scale"].eq("paper").all()


def test_paper_notes_say_whether_they_describe_the_rendered_runs():
    frame = pd.DataFrame({"arm": ["a", "b"], "seed": [0, 0],
                          "start_time": pd.to_datetime(["2026-12-15 10:00", "2026-12-16 09:00"], utc=True),
                          f"tags.{tracking.TAG_GIT}": ["ac8211a81eddce8ab1abd798a6e52bcfb254ef40"] * 2})
    runs = report.Runs(figure=FIGURE, profile="paper", frame=frame)
    assert runs.provenance() == "started 2026-12-15 to 2026-12-16 at commit ac8211a"
    same = report.PaperNotes("text", runs="the runs of commit ac8211a", commits=("ac8211a",))
    assert report._paper_notes_origin(same, runs) == ("*Written by hand for the runs rendered above: the runs of commit "
                                                      "ac8211a. A dated quote: its numbers were typed from those runs, "
                                                      "not computed when this report was rendered.*")
    other = report.PaperNotes("text", runs="the runs of commit 7b862cf", commits=("7b862cf",))
    assert "out of date" in report._paper_notes_origin(other, runs)
    unknown = report.PaperNotes("text", runs="the runs of report commit 5f41f06")
    line = report._paper_notes_origin(unknown, runs)
    assert "5f41f06" in line and "2 paper runs, started 2026-12-15 to 2026-12-16 at commit ac8211a" in line


def test_filter_notes_count_the_frozen_runs():
    """RVM-RL's filter record from the 0/1 `accepted` metric: acceptance share, the last
    accepted minibatch per run, and the runs frozen for at least their last 10 minibatches."""
    import numpy as np

    from experiments.fig_4_3 import filter_notes

    steps = np.arange(1, 31)
    runs = np.ones((3, 30))
    runs[1, 15:] = 0.0  # last accepted: 15, frozen for 15 minibatches
    runs[2, :] = 0.0  # never accepted
    runs[0, 25:] = 0.0  # last accepted 25: rejected only the last 5
    text = filter_notes((steps, runs))
    assert f"accepted {100 * runs.mean():.0f}% of the fits (runs 0–83%)" in text
    assert "per run: 25, 15, 0 (of 30)" in text
    assert "2 of 3 runs rejected every fit of their final 10 minibatches or more" in text
