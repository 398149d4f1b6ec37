"""A report renders exactly the runs of its configs (sbrl/report/selection.py); studies
(conf/study/, sbrl/report/studies.py); run names that say what a run is."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pandas as pd
import pytest

from conftest import store_uri
from sbrl import app, report, tracking
from sbrl.config import PRIMARY
from sbrl.report.studies import SENSITIVITY_COLUMNS, load_study, study_names
from test_harness import run_smoke

FIGURE, EXPERIMENT = "fig-6.2", "fig_6_2"
STUDY = "fig_6_2_gamma"


def run_with(overrides):
    """One smoke job with ``overrides`` (as on the command line), in this process."""
    overrides = [*overrides, "profile=smoke"]
    return app.run_job(app.compose_job(overrides), overrides)


@pytest.fixture
def store(tmp_path, monkeypatch):
    """fig-6.2's smoke sweep (both arms, seeds 0 and 1) in a fresh store."""
    uri = store_uri(tmp_path / "store")
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    for arm in ("frvm", "rvm"):
        for seed in (0, 1):
            run_smoke(EXPERIMENT, f"{EXPERIMENT}/{arm}", seed)
    return uri


def claims_of(target):
    frame = pd.read_csv(target / "claims.csv")
    return frame[["claim_id", "reading", "value", "ci_low", "ci_high", "verdict", "runs"]]


def test_runs_of_other_settings_are_left_out_and_counted(store, tmp_path, caplog):
    """The scenario of a user's override run: its runs never reach a claim, the figure or
    data.csv, and the report (and the terminal) count them in one line."""
    before = report.render(FIGURE, profile="smoke", out_dir=tmp_path / "before", log_to_mlflow=False)
    for seed in (0, 1):
        run_with([f"experiment={EXPERIMENT}", f"arm={EXPERIMENT}/frvm", f"seed={seed}", "fa.gamma=3.0"])
    # a run of an arm that no longer exists (its config file since removed)
    client = tracking.client()
    exp = client.get_experiment_by_name(FIGURE)
    gone = client.create_run(exp.experiment_id, tags={
        tracking.TAG_KIND: "job", tracking.TAG_ARM: "retired", tracking.TAG_SEED: "0",
        tracking.TAG_PROFILE: "smoke", tracking.TAG_READING: "primary", tracking.TAG_CONFIG_HASH: "0" * 16})
    client.set_terminated(gone.info.run_id, "FINISHED")

    runs = report.load_runs(FIGURE, "smoke")
    assert len(runs) == 4 and set(runs.frame["arm"]) == {"frvm", "rvm"}
    assert runs.left_out.other_settings == Counter({"fa.gamma=3.0": 2}) and runs.left_out.gone == 1
    line = "left out: 2 runs with other settings (fa.gamma=3.0); 1 run of configs no longer composed"
    assert runs.left_out.text() == line

    with caplog.at_level("INFO", logger="sbrl.report"):
        after = report.render(FIGURE, profile="smoke", out_dir=tmp_path / "after", log_to_mlflow=False)
    assert any(line in r.getMessage() for r in caplog.records)
    pd.testing.assert_frame_equal(claims_of(after), claims_of(before))
    pd.testing.assert_frame_equal(pd.read_csv(after / "data.csv"), pd.read_csv(before / "data.csv"))
    assert line in (after / "README.md").read_text()
    assert "left out" not in (before / "README.md").read_text()


def test_a_forced_rerun_of_the_same_config_is_the_one_rendered(store, tmp_path):
    newer = run_with([f"experiment={EXPERIMENT}", f"arm={EXPERIMENT}/rvm", "seed=1", "force=true"])
    runs = report.load_runs(FIGURE, "smoke")
    assert newer in set(runs.frame["run_id"]) and len(runs) == 4 and not runs.left_out


def test_a_study_renders_its_section_and_sensitivity_csv_and_no_verdict(store, tmp_path):
    """A two-value smoke study of fig-6.2 (seeds 100 and 101): its Studies section and
    sensitivity.csv, with the same statistic as the verdict at each value, and verdict rows
    that are those of the runs without the study."""
    before = report.render(FIGURE, profile="smoke", out_dir=tmp_path / "before", log_to_mlflow=False)
    values = ("0.02", "0.2")
    for value in values:
        for arm in ("frvm", "rvm"):
            for seed in (100, 101):
                run_id = run_with([f"study={STUDY}", f"arm={EXPERIMENT}/{arm}", f"seed={seed}", f"fa.gamma={value}"])
                tags = tracking.client().get_run(run_id).data.tags
                assert tags[tracking.TAG_STUDY] == STUDY and tags["sbrl.study.fa.gamma"] == value
    after = report.render(FIGURE, profile="smoke", out_dir=tmp_path / "after", log_to_mlflow=False)
    pd.testing.assert_frame_equal(claims_of(after), claims_of(before))
    sensitivity = pd.read_csv(after / "sensitivity.csv", dtype={"value": str})
    assert list(sensitivity.columns) == SENSITIVITY_COLUMNS
    assert list(sensitivity["value"]) == list(values) and set(sensitivity["claim_id"]) == {"C-6.2-fixed-fit"}
    assert sensitivity["seeds"].eq("100 101").all() and sensitivity["text_n_rv"].isna().all()
    assert (sensitivity["ci_low"] <= sensitivity["statistic"]).all()
    assert (sensitivity["statistic"] <= sensitivity["ci_high"]).all()
    # each value's statistic is the verdict's statistic on that value's runs
    study_runs = report.load_runs(FIGURE, "smoke").studies
    for value, row in zip(values, sensitivity.itertuples()):
        mine = study_runs[study_runs["tags.sbrl.study.fa.gamma"] == value]
        rms = mine.groupby("arm")["metrics.final_rms"].mean()
        assert row.statistic == pytest.approx(rms["frvm"] / rms["rvm"], rel=1e-12)
        assert row.n_rv == pytest.approx(mine[mine.arm == "rvm"]["metrics.final_n_rv"].mean())
    readme = (after / "README.md").read_text()
    assert "## Studies" in readme and f"### Study `{STUDY}` (version 1)" in readme
    assert (after / f"study-{STUDY}.png").stat().st_size > 0
    assert "8 runs of studies (rendered under Studies only)" in readme
    # the pilot protocol's choice: the value furthest to the claim's side (<= 1.5: the smallest ratio)
    best = sensitivity.loc[sensitivity["statistic"].idxmin(), "value"]
    assert f"- `pilot_tuned`: fa.gamma = {best} — the best C-6.2-fixed-fit statistic over the grid" in readme
    assert "rv_calibrated" not in readme  # the study gives no text count
    # the study alone (before any verdict run would exist): the same rows
    from sbrl.report.studies import render_alone

    alone = render_alone(STUDY, "smoke", tmp_path / "alone")
    pd.testing.assert_frame_equal(pd.read_csv(alone / "sensitivity.csv", dtype={"value": str}), sensitivity)
    assert "- `pilot_tuned`" in (alone / "README.md").read_text()


def test_every_committed_study_composes_and_names_its_grid():
    for name in study_names():
        study = load_study(app.CONF_DIR / "study" / f"{name}.yaml")
        assert study.claims and study.parameters and all(len(study.grid[p]) >= 2 for p in study.parameters)
        assert min(study.seeds) >= 100, f"{name}: a study's seeds are pilot seeds (100 and up), never a verdict's"
        assert app.preflight(["-m", f"study={name}", "profile=smoke"]) > 0


def test_run_names_say_what_the_run_is():
    cfg = app.compose_job(["experiment=fig_4_3", "arm=fig_4_3/rvm", "reading=tau_relative", "seed=3"])
    assert tracking.run_name(cfg) == "rvm·tau_relative·seed3"
    cfg = app.compose_job(["experiment=fig_6_2", "arm=fig_6_2/frvm", "seed=1", "fa.gamma=3.0"])
    assert tracking.run_name(cfg, ["experiment=fig_6_2", "arm=fig_6_2/frvm", "seed=1", "fa.gamma=3.0"]) == \
        "frvm·fa.gamma=3.0·seed1"
    cfg = app.compose_job([f"study={STUDY}", "arm=fig_6_2/rvm", "seed=100", "fa.gamma=0.2"])
    assert tracking.run_name(cfg, ["fa.gamma=0.2", "seed=100"]) == f"rvm·{STUDY}·fa.gamma=0.2·seed100"


def test_fig_4_3_runs_table_has_no_two_rows_of_one_name(tmp_path, monkeypatch):
    """Every reading of fig-4.3's sweep for one seed (smoke): the MLflow runs table's names
    are distinct (they were four identical ``rvm-seed0`` rows)."""
    monkeypatch.setenv("MLFLOW_TRACKING_URI", store_uri(tmp_path))
    for reading in app.readings_of("fig_4_3"):
        for arm in ("rvm", "nn"):
            run_smoke("fig_4_3", f"fig_4_3/{arm}", 0, f"reading={reading}")
    runs = tracking.client().search_runs([tracking.client().get_experiment_by_name("fig-4.3").experiment_id],
                                         filter_string="tags.`sbrl.kind` = 'job'")
    names = [r.info.run_name for r in runs]
    assert len(names) >= 5 and len(set(names)) == len(names), names


def test_a_study_with_baselines_compares_them_on_its_own_seeds(tmp_path, monkeypatch):
    """fig-4.3's kernel-width study: RVM-RL at two widths on pilot seeds, against NN and GPTD
    run at their own configs on the same seeds (its baseline sweep); those baseline runs are
    on pilot seeds, so they never reach a verdict row, which is counted."""
    from sbrl.report.studies import baseline_sweep

    monkeypatch.setenv("MLFLOW_TRACKING_URI", store_uri(tmp_path))
    for arm in ("rvm", "nn", "gptd"):
        for seed in (0, 1):
            run_smoke("fig_4_3", f"fig_4_3/{arm}", seed)
    assert baseline_sweep("fig_4_3_gamma") == \
        "experiment=fig_4_3 arm=fig_4_3/nn,fig_4_3/gptd seed=range(100,105) reading=primary"
    for seed in (100, 101):
        for arm in ("nn", "gptd"):
            run_smoke("fig_4_3", f"fig_4_3/{arm}", seed)
        for value in ("0.1", "1.0"):
            run_with(["study=fig_4_3_gamma", "arm=fig_4_3/rvm", f"seed={seed}", f"fa.gamma={value}"])
    runs = report.load_runs("fig-4.3", "smoke")
    assert runs.frame["seed"].max() == 1 and runs.left_out.pilot == 4 and runs.left_out.study == 4
    target = report.render("fig-4.3", profile="smoke", out_dir=tmp_path / "out", log_to_mlflow=False)
    claims = pd.read_csv(target / "claims.csv")
    assert claims["runs"].eq(6).all()
    sensitivity = pd.read_csv(target / "sensitivity.csv", dtype={"value": str})
    assert set(sensitivity["claim_id"]) == {"C-4.3-rvm-fewest-steps", "C-4.3-nn-oscillates",
                                            "C-4.3-gptd-stable-slower"}
    assert sensitivity.groupby("value").size().to_dict() == {"0.1": 3, "1.0": 3}
    assert sensitivity["text_n_rv"].eq(11.5).all() and sensitivity["n_rv"].notna().all()
    readme = (target / "README.md").read_text()
    assert "compared with nn, gptd at the experiment's own config on the same seeds" in readme
    assert "4 runs on pilot seeds" in readme
    # every primary claim that does not hold ends its note with the study's computed sentence
    primary = claims[claims.primary & ~claims.extra_seeds.astype(bool)]
    for row in primary.itertuples():
        assert ("Study `fig_4_3_gamma`: holds" in str(row.note)) == (row.verdict != "holds"), row
        assert ("not yet run on the paper seeds" in str(row.note)) == (row.verdict != "holds"), row
    # with pilot_tuned run on the paper seeds, the sentence ends with what it gives there
    for seed in (0, 1):
        run_smoke("fig_4_3", "fig_4_3/rvm", seed, "reading=pilot_tuned")
    target = report.render("fig-4.3", profile="smoke", out_dir=tmp_path / "out", log_to_mlflow=False)
    claims = pd.read_csv(target / "claims.csv")
    tuned = claims[claims.reading == "pilot_tuned"].set_index("claim_id")
    for row in claims[claims.primary & ~claims.extra_seeds.astype(bool) & (claims.verdict != "holds")].itertuples():
        verdict = {"holds": "holds", "fails": "fails"}.get(tuned.loc[row.claim_id, "verdict"], "is inconclusive")
        assert f"on the paper seeds 0 1 at fa.gamma = 0.316 (reading `pilot_tuned`) it {verdict}: " in row.note, row.note
    rv = sensitivity.drop_duplicates("value")
    nearest = rv.loc[np.abs(np.log(rv["n_rv"] / 11.5)).idxmin(), "value"]
    assert f"- `rv_calibrated`: fa.gamma = {nearest} — the mean final RV count nearest the text's 11.5" in readme


def test_the_derived_readings_are_current_and_chosen_on_pilot_seeds_only():
    """conf/reading/pilot_tuned.yaml and rv_calibrated.yaml are what `python -m
    sbrl.report.studies --derive` writes from the committed pilot results, and each case sets
    the value the pilot protocol picks from them (sbrl.report.studies.choices)."""
    import yaml

    from sbrl.report import thresholds
    from sbrl.report.studies import COMMITTED_STUDIES, choices, derived_readings, figure_of

    derived = derived_readings()
    for reading, text in derived.items():
        committed = (app.CONF_DIR / "reading" / f"{reading}.yaml").read_text()
        assert committed == text, f"conf/reading/{reading}.yaml is stale: run python -m sbrl.report.studies --derive"
    for name in study_names():
        path = COMMITTED_STUDIES / name / "sensitivity.csv"
        if not path.exists():
            continue
        rows = pd.read_csv(path, dtype={"value": str})
        assert rows["seeds"].map(lambda s: min(int(x) for x in str(s).replace("-", " ").split())).ge(100).all()
        study = load_study(app.CONF_DIR / "study" / f"{name}.yaml")
        for reading, (value, _, _) in choices(study, rows, thresholds()).items():
            cases = yaml.safe_load(derived[reading])["reading_cases"]
            mine = [c for c in cases if c["when"]["figure"] == figure_of(name)]
            assert mine and all(c["sets"] == {study.parameters[0]: float(value)} for c in mine), (reading, mine)


def test_a_derived_reading_changes_only_its_studys_arm():
    # fig-4.3's kernel-width study: the RVM-RL arm at the chosen widths, NN and GPTD as published
    for reading in ("pilot_tuned", "rv_calibrated"):
        assert app.reading_changes("fig_4_3", "rvm", reading, profile="smoke") == ["fa.gamma"]
        assert app.reading_changes("fig_4_3", "nn", reading, profile="smoke") == []
    tuned = app.compose_job(["experiment=fig_4_3", "arm=fig_4_3/rvm", "reading=pilot_tuned"])
    primary = app.compose_job(["experiment=fig_4_3", "arm=fig_4_3/rvm"])
    assert tracking.config_hash(tuned) != tracking.config_hash(primary)
    assert "reading_cases" not in tracking.job_config(primary) or primary.reading_cases is None
    # a case derived later for another figure leaves this job's identity (its runs) as it is
    before = tracking.config_hash(tuned)
    tuned.reading_cases.append({"when": {"figure": "fig-4.6", "arm": "rvm"}, "sets": {"fa.gamma": 3.16}})
    assert tracking.config_hash(tuned) == before and "reading_cases" not in tracking.job_config(tuned)


def test_a_sparsity_claim_under_rv_calibrated_is_marked_calibrated_not_evidence():
    from sbrl.report import Claim, claims_frame, thresholds
    from sbrl.report.studies import CALIBRATED, SPARSITY_CLAIMS

    claims = [Claim("C-4.8-few-snapshots", "about a dozen RVs", "12 RVs", note="a note"),
              Claim("C-4.3-rvm-fewest-steps", "fewest steps", "fewer")]
    calibrated = claims_frame(claims, "smoke", 2, "rv_calibrated").set_index("claim_id")["note"]
    assert calibrated["C-4.8-few-snapshots"] == f"{CALIBRATED} a note"
    assert CALIBRATED not in str(calibrated["C-4.3-rvm-fewest-steps"])  # a learning claim: evidence as ever
    for reading in (PRIMARY, "pilot_tuned"):
        assert claims_frame(claims, "smoke", 2, reading).set_index("claim_id")["note"]["C-4.8-few-snapshots"] == "a note"
    assert set(SPARSITY_CLAIMS) <= set(thresholds())  # claims of the catalogue


def test_a_reading_reaches_the_reports_that_read_its_runs(tmp_path, monkeypatch):
    """fig-4.8 draws fig-4.3's agents and table-4.1 counts fig-4.3's RVs: under
    rv_calibrated both read fig-4.3's rv_calibrated runs, and their sparsity claims say
    they are calibrated."""
    import sbrl.report as report
    from sbrl.report.studies import CALIBRATED

    monkeypatch.setenv("MLFLOW_TRACKING_URI", store_uri(tmp_path / "store"))
    for seed in (0, 1):
        run_smoke("table_4_1", "table_4_1/svr_ac", seed)
        for reading in (PRIMARY, "rv_calibrated"):
            cfg, _ = run_smoke("fig_4_8", "fig_4_8/rvm", seed, f"reading={reading}")  # fig-4.3's run first
            assert cfg.reading_changed == ([] if reading == PRIMARY else ["source:fa.gamma"])
    calibrated = tracking.find_job_run("fig-4.3", "rvm", 1, "smoke", "rv_calibrated").info.run_id
    drawn = tracking.find_job_run("fig-4.8", "rvm", 1, "smoke", "rv_calibrated")
    assert drawn.data.tags["sbrl.source_run"] == calibrated
    for figure, claim in (("fig-4.8", "C-4.8-few-snapshots"), ("table-4.1", "C-4.1-sparser")):
        target = report.render(figure, profile="smoke", out_dir=tmp_path / "out", log_to_mlflow=False)
        claims = pd.read_csv(target / "claims.csv").set_index("reading")
        assert list(claims.index) == [PRIMARY, "rv_calibrated"] and (claims["claim_id"] == claim).all()
        assert claims.loc["rv_calibrated", "note"].startswith(CALIBRATED)
        assert not str(claims.loc[PRIMARY, "note"]).startswith(CALIBRATED)
        assert (target / "figure-rv_calibrated.png").exists()



def test_a_readings_stand_ins_are_compared_on_its_own_seeds_only(tmp_path, monkeypatch):
    """The primary runs of NN and GPTD stand in for tau_relative (which leaves them as they
    are) on the seeds tau_relative ran, not on the primary's extra seeds: a reading's
    extra-seeds row would compare its RVM-RL on 2 seeds with NN on 3."""
    monkeypatch.setenv("MLFLOW_TRACKING_URI", store_uri(tmp_path / "store"))
    for seed in (0, 1, 2):  # seed 2: an extra seed (the smoke profile's text has 2 runs)
        for arm in ("rvm", "nn", "gptd"):
            run_smoke("fig_4_3", f"fig_4_3/{arm}", seed)
    for seed in (0, 1):
        run_smoke("fig_4_3", "fig_4_3/rvm", seed, "reading=tau_relative")
    target = report.render("fig-4.3", profile="smoke", out_dir=tmp_path / "out", log_to_mlflow=False)
    claims = pd.read_csv(target / "claims.csv")
    extra = claims[claims.extra_seeds.astype(bool)]
    assert set(extra["reading"]) == {PRIMARY} and extra["runs"].eq(9).all()
    assert claims[claims.reading == "tau_relative"]["runs"].eq(6).all()


def test_pilots_that_do_not_discriminate_keep_the_published_setting():
    """fig-6.4's pilots: fRVM-RL and RVM-RL never reach the optimum, so C-6.4-faster is 0 at
    every γ_k; pilot_tuned then keeps the published 20, and of tied values that leave it
    out, takes the one nearest it (in log ratio)."""
    from sbrl.report import thresholds
    from sbrl.report.studies import choices

    study = load_study(app.CONF_DIR / "study" / "fig_6_4_gamma.yaml")

    def rows(statistics):
        return pd.DataFrame({"value": list(statistics), "claim_id": "C-6.4-faster", "statistic": list(statistics.values()),
                             "ci_low": 0.0, "ci_high": 0.0, "n_rv": np.nan, "text_n_rv": np.nan, "seeds": "100-104"})

    flat = choices(study, rows({"2.0": 0.0, "6.32": 0.0, "20.0": 0.0, "63.2": 0.0, "200.0": 0.0}), thresholds())
    assert flat["pilot_tuned"][0] == "20.0" and "5 values tie" in flat["pilot_tuned"][1]
    two = choices(study, rows({"2.0": 5.0, "6.32": 5.0, "20.0": 0.0, "63.2": 1.0, "200.0": 0.0}), thresholds())
    assert two["pilot_tuned"][0] == "6.32"
    one = choices(study, rows({"2.0": 5.0, "6.32": 0.0, "20.0": 0.0, "63.2": 1.0, "200.0": 0.0}), thresholds())
    assert one["pilot_tuned"][0] == "2.0" and "tie" not in one["pilot_tuned"][1]
