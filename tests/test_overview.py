"""The index computed from claims.csv alone: the per-figure summary in the dissertation's
order, the reasons, the forest plot's relative margins, the seeds bound, the top table's
extra-seeds column, and the committed reports/README.md being what the code makes of the
committed claims.csv files."""

from __future__ import annotations

import shutil

import numpy as np
import pandas as pd
import pytest

from conftest import REPO
from sbrl import report
from sbrl.report import overview
from sbrl.report.__main__ import main
from sbrl.report.verdicts import SEEDS_BOUND, Threshold


def row(claim_id, value, low, high, threshold, verdict, reading="primary", extra=False, seeds=np.nan, runs=20):
    return {"claim_id": claim_id, "reading": reading, "primary": reading == "primary", "extra_seeds": extra,
            "dissertation": "d", "measured": "m", "statistic": "s", "value": value, "ci_low": low, "ci_high": high,
            "threshold": threshold, "verdict": verdict, "seeds_needed": seeds, "holds": None, "scale": "paper",
            "runs": runs, "note": ""}


def write_claims(directory, figure, rows):
    (directory / figure).mkdir(parents=True)
    pd.DataFrame(rows, columns=report.CLAIM_COLUMNS).to_csv(directory / figure / "claims.csv", index=False)


@pytest.fixture
def three_figures(tmp_path):
    write_claims(tmp_path, "table-4.1", [row("C-4.1-sparser", 2.6, 1.7, 3.8, ">= 10", "fails")])
    write_claims(tmp_path, "fig-4.6", [row("C-4.6-a", 5.0, 2.0, 8.0, "> 0", "holds"),
                                       row("C-4.6-b", 0.2, 0.02, 0.4, "> 0", "holds")])
    write_claims(tmp_path, "fig-4.3", [
        row("C-4.3-x", -185, -462, 2.45, "> 0", "inconclusive", seeds=11),
        row("C-4.3-y", 7.6, -27.6, 28.9, "> 0", "inconclusive", seeds=213),
        row("C-4.3-x", -115, -304, -3.9, "> 0", "fails", reading="target_last_rvm"),
        row("C-4.3-x", -59.2, -124, -12.4, "> 0", "fails", extra=True, runs=132),
        row("C-4.3-y", 3.0, -20, 25, "> 0", "inconclusive", extra=True, seeds=4630, runs=132)])
    return tmp_path


def summary(index_text):
    lines = index_text.split("## By figure")[1].split("## Every claim")[0].splitlines()
    return [line for line in lines if line.startswith("| [")]


def test_the_summary_has_one_row_per_figure_in_the_dissertations_order(three_figures):
    index = report.write_index(three_figures, scale="paper").read_text()
    rows = summary(index)
    # CATALOGUE.md's order: fig-4.3, fig-4.4, fig-4.6, fig-4.7, table-4.1 (not by number)
    assert [r.split("]")[0][3:] for r in rows] == ["fig-4.3", "fig-4.6", "table-4.1"]
    fig43, fig46, table41 = rows
    # the text's seeds: two inconclusive; on extra seeds one fails, one stays open
    assert "| 2 | 0 / 0 / 2 | 0 / 1 / 1 (2 of 2 claims, 132 runs) |" in fig43
    assert "worst failing: C-4.3-x (extra seeds): -59.2 [-124, -12.4] vs > 0" in fig43
    assert "| 2 | 2 / 0 / 0 | — |" in fig46
    # every claim holds: the one whose interval comes nearest to its threshold, relative to its
    # scale (a: 2 of 8 above it, b: 0.02 of 0.4)
    assert "nearest to its threshold: C-4.6-b: 0.2 [0.02, 0.4] vs > 0" in fig46
    assert "worst failing: C-4.1-sparser: 2.6 [1.7, 3.8] vs >= 10" in table41
    # the detailed table keeps every row, figures in the same order
    detail = [line for line in index.split("## Every claim")[1].splitlines() if line.startswith("| [")]
    assert len(detail) == 8 and detail[0].startswith("| [fig-4.3]") and detail[-1].startswith("| [table-4.1]")
    assert (three_figures / "overview.png").stat().st_size > 0 and "![every claim](overview.png)" in index


def test_an_open_figure_names_the_claim_nearest_to_a_verdict(tmp_path):
    write_claims(tmp_path, "fig-3.1", [row("C-3.1-a", 0.5, -0.4, 1.3, "> 0", "inconclusive", seeds=33),
                                       row("C-3.1-b", 0.1, -0.4, 1.3, "> 0", "inconclusive", seeds=400)])
    [line] = summary(report.write_index(tmp_path, scale="paper").read_text())
    assert "nearest to a verdict: C-3.1-a: 0.5 [-0.4, 1.3] vs > 0, ~33 seeds per arm would decide it" in line


def test_a_figure_without_claims_says_so(tmp_path):
    write_claims(tmp_path, "fig-4.9", [])
    (tmp_path / "fig-4.9" / "README.md").write_text("# fig-4.9\n\nScale: **paper**, 10 runs (rvm).\n")
    [line] = summary(report.write_index(tmp_path, scale="paper").read_text())
    assert line.startswith("| [fig-4.9](fig-4.9/README.md) | 0 | — | — | no measured claim")
    assert not (tmp_path / "overview.png").exists()  # nothing to plot
    # at the other scale the report is not listed
    assert summary(report.write_index(tmp_path, scale="smoke").read_text()) == []


def test_a_seeds_estimate_beyond_the_bound_says_more_seeds_would_not_decide_it():
    near = pd.Series(row("C", 0.806, 0.678, 0.871, ">= 0.8", "inconclusive", seeds=SEEDS_BOUND + 1))
    assert report.verdict_text(near) == f"inconclusive (more seeds would not decide it: over {SEEDS_BOUND} per arm)"
    within = pd.Series(row("C", 0.5, -0.4, 1.3, "> 0", "inconclusive", seeds=SEEDS_BOUND))
    assert report.verdict_text(within) == f"inconclusive (~{SEEDS_BOUND} seeds per arm would decide it)"


@pytest.mark.parametrize("value, low, high, threshold, verdict", [
    (-185, -462, 2.45, "> 0", "inconclusive"), (2.6, 1.7, 3.8, ">= 10", "fails"),
    (-0.36, -0.44, -0.29, "< 0", "holds"), (0.17, 0.007, 0.34, "< 0.9", "holds"),
    (1.0, 1.0, 1.0, "<= -0.8", "fails"), (0.919, 0.866, 0.96, ">= 0.9", "inconclusive")])
def test_relative_margins_keep_the_side_and_whether_the_interval_straddles(value, low, high, threshold, verdict):
    m, lo, hi = overview.relative_margin(pd.Series(row("C", value, low, high, threshold, verdict)))
    assert -2 <= lo <= m <= hi <= 2
    t = Threshold.parse(threshold)
    assert np.sign(m) == np.sign(t.margin(value))
    assert (lo < 0 < hi) == (verdict == "inconclusive")
    assert (lo > 0) == (verdict == "holds")


def test_the_top_table_shows_the_extra_seeds_verdict_beside_the_texts():
    claims = pd.DataFrame([row("C-4.3-x", -185, -462, 2.45, "> 0", "inconclusive", seeds=11),
                           row("C-4.3-z", 1.0, 0.5, 1.5, "> 0", "holds")], columns=report.CLAIM_COLUMNS)
    extra = pd.DataFrame([row("C-4.3-x", -59.2, -124, -12.4, "> 0", "fails", extra=True, runs=132)],
                         columns=report.CLAIM_COLUMNS)
    head, _, x, z = report._claims_table(claims, extra)
    assert head.endswith("| verdict | with extra seeds |")
    assert x.endswith("| inconclusive (~11 seeds per arm would decide it) | **fails**: -59.2 [-124, -12.4] vs > 0 "
                      "(132 runs) |")
    assert z.endswith("| holds | — |")
    assert report._claims_table(claims)[0].endswith("| verdict |")  # no extra seeds, no column
    [empty] = report._claims_table(claims.iloc[0:0])
    assert "no measured claim" in empty


def test_the_committed_index_is_what_the_committed_claims_make(tmp_path, monkeypatch, capsys):
    """reports/README.md and overview.png regenerate from the committed claims.csv alone
    (`python -m sbrl.report --index`, no store): the committed index is up to date."""
    reports = tmp_path / "reports"
    shutil.copytree(REPO / "reports", reports)
    monkeypatch.setattr(report, "REPORTS_DIR", reports)
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{tmp_path / 'no-store.db'}")
    (reports / "README.md").unlink()
    (reports / "overview.png").unlink()
    assert main(["--index"]) == 0
    assert (reports / "README.md").read_text() == (REPO / "reports" / "README.md").read_text()
    assert (reports / "overview.png").stat().st_size > 0
    assert not (tmp_path / "no-store.db").exists()
    rows = summary((reports / "README.md").read_text())
    assert len(rows) == len(report.experiment_modules())
    order = overview.dissertation_order()
    figures = [r.split("]")[0][3:] for r in rows]
    assert figures == sorted(figures, key=order.index)
