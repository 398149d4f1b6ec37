"""The readings of the text (conf/reading/): what each changes, where, and how sweeps and
reports treat an arm a reading leaves alone."""

from __future__ import annotations

import re

import pytest
from omegaconf import OmegaConf

from conftest import REPO, job_runs
from sbrl import app
from sbrl.config import PRIMARY, apply_reading

READINGS = sorted(p.stem for p in (REPO / "conf" / "reading").glob("*.yaml"))
EXPERIMENTS = sorted(p.stem for p in (REPO / "conf" / "experiment").glob("*.yaml"))


def changes(experiment: str, arm: str, reading: str):
    return app.reading_changes(experiment, arm, reading, profile="smoke")


@pytest.mark.parametrize("reading", READINGS)
def test_each_reading_names_itself_and_quotes_its_sentence(reading):
    spec = OmegaConf.load(REPO / "conf" / "reading" / f"{reading}.yaml")
    assert spec.reading == reading
    text = app.reading_text(reading)
    if reading != PRIMARY:
        quoted = re.search(r'"[^"]{10,}"', text) or "The text is silent" in text
        assert quoted, f"{reading}: its comment neither quotes the sentence it reads nor says the text is silent"
        assert "Primary:" in text and "This reading:" in text, reading
        assert spec.get("reading_sets") or spec.get("reading_cases"), f"{reading} changes nothing"


def test_every_swept_reading_exists_and_changes_some_arm_of_its_experiment():
    for experiment in EXPERIMENTS:
        readings = app.readings_of(experiment)
        assert readings[0] == PRIMARY
        for reading in readings[1:]:
            assert reading in READINGS, f"{experiment} sweeps unknown reading {reading}"
            arms = [a.split("/")[1] for a in app.arms_of(experiment)]
            assert any(changes(experiment, arm, reading) for arm in arms), (experiment, reading)


def test_a_figure_that_reads_trained_agents_sweeps_its_sources_readings_that_reach_it():
    sources = {e: OmegaConf.load(REPO / "conf" / "experiment" / f"{e}.yaml").get("source") for e in EXPERIMENTS}
    for experiment, source in sources.items():
        if not source:
            continue
        source = app.experiment_named(str(source))
        arms = [a.split("/")[1] for a in app.arms_of(experiment)]
        # a reading reaches an arm of this figure when it changes the source's job of that arm
        reaching = [r for r in app.readings_of(source) if r == PRIMARY or any(changes(source, arm, r) for arm in arms)]
        assert app.readings_of(experiment) == reaching, experiment
    # a reading changes such a job through the source's job of its arm: its keys as source:<key>
    assert changes("fig_4_8", "rvm", "pilot_tuned") == ["source:fa.gamma"]
    assert changes("fig_4_4", "nn", "pilot_tuned") == [] and changes("fig_4_4", "nn", "nn_reinit") == ["source:agent.warm_start"]
    assert changes("fig_5_6", "rv_sampling", "arm_centred") == ["source:env.kwargs.axis_y"]


def test_a_figure_reading_a_trained_agent_acts_in_the_env_the_agent_learned_in():
    from sbrl.report.selection import source_config

    job = app.compose_job(["experiment=fig_5_6", "arm=fig_5_6/rv_sampling", "reading=arm_centred", "profile=smoke"])
    job.seed = 3
    source = source_config(job)
    assert job.env.kwargs.axis_y == 0.5 and source.env.kwargs.axis_y == 0.0
    assert source.figure == "fig-5.5" and source.seed == 3 and source.reading == "arm_centred"


def test_a_reading_applies_only_where_its_condition_and_keys_hold():
    # the RMSE filter's reading changes RVM-RL, not neural fitted Q (no filter) nor GPTD
    assert sorted(changes("fig_4_3", "rvm", "tau_relative")) == ["agent.filter", "agent.filter_threshold"]
    assert changes("fig_4_3", "nn", "tau_relative") == []
    assert changes("fig_4_3", "gptd", "tau_relative") == []
    assert changes("fig_4_3", "nn", "nn_reinit") == ["agent.warm_start"]
    # the online RVMs' guard: GPTD has no such key
    assert changes("fig_3_4", "morvm_egreedy", "guard_loose") == ["fa.max_cosine"]
    assert changes("fig_3_4", "gptd", "guard_loose") == []
    # the walls are the env's: every arm of the marble figure, GPTD included
    assert changes("fig_3_4", "gptd", "walls_clipped") == ["env.kwargs.absorbing_walls"]
    # the arm's pose (an env kwarg), for the RV-sampling arms only
    assert changes("fig_5_7", "rv_sampling", "arm_centred") == ["env.kwargs.axis_y"]
    assert changes("fig_5_5", "rv_sampling", "arm_centred") == ["env.kwargs.axis_y"]
    assert changes("fig_5_5", "rv_gradient", "arm_centred") == []
    centred = app.compose_job(["experiment=fig_5_7", "arm=fig_5_7/rv_sampling", "reading=arm_centred"])
    assert OmegaConf.to_container(centred.env.kwargs) == {"goals": [[4, 2], [4, -2]], "goal_in_obs": True, "axis_y": 0.0}
    cfg = app.compose_job(["experiment=fig_3_3", "arm=fig_3_3/n101", "reading=chain_kernel_relative"])
    assert cfg.fa.bounds is None and cfg.reading == "chain_kernel_relative"
    primary = app.compose_job(["experiment=fig_3_3", "arm=fig_3_3/n101"])
    assert OmegaConf.to_container(primary.fa.bounds) == [[0.0, -1.0], [20.0, 1.0]]


def test_applying_a_reading_twice_changes_nothing_more():
    cfg = app.compose_job(["experiment=fig_4_6", "arm=fig_4_6/rvm", "reading=discard_zero"])
    assert cfg.agent.blend_discarded == "zero"
    before = OmegaConf.to_container(cfg)
    assert apply_reading(cfg) == ["agent.blend_discarded"]  # what it changed, recorded once
    assert OmegaConf.to_container(cfg) == before


def test_the_record_of_a_reading_is_not_part_of_the_jobs_identity():
    from sbrl import tracking

    cfg = app.compose_job(["experiment=fig_4_3", "arm=fig_4_3/rvm", "reading=tau_relative"])
    assert "reading_changed" not in tracking.job_config(cfg)
    fresh = app.compose_job(["experiment=fig_4_3", "arm=fig_4_3/rvm", "reading=tau_relative"])
    assert tracking.config_hash(cfg) == tracking.config_hash(fresh)


def test_a_composed_job_under_a_reading_runs(tracking_store):
    cfg = app.compose_job(["experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/orvm", "reading=guard_loose"])
    assert app.run_job(cfg) is not None
    runs = job_runs(tracking_store, "fig-3.1")
    assert [r.data.tags["sbrl.reading"] for r in runs] == ["guard_loose"]
    assert runs[0].data.params["fa.max_cosine"] == "0.99"


def test_a_job_whose_reading_leaves_its_arm_alone_is_skipped(tracking_store):
    cfg = app.compose_job(["experiment=fig_4_3", "profile=smoke", "arm=fig_4_3/gptd", "reading=transfer_latest"])
    assert app.run_job(cfg) is None
    assert job_runs(tracking_store, "fig-4.3") == []


def test_a_reading_whose_runs_are_incomplete_is_not_rendered(tracking_store, tmp_path):
    import pandas as pd

    from sbrl import report

    for arm in ("orvm", "borvm", "morvm"):
        for seed in (0, 1):
            app.run_job(app.compose_job(["experiment=fig_3_1", "profile=smoke", f"arm=fig_3_1/{arm}", f"seed={seed}"]))
    # the guard's sweep stopped after one job: judged on it, its verdicts would mislead
    app.run_job(app.compose_job(["experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/orvm", "seed=0",
                                 "reading=guard_loose"]))
    target = report.render("fig-3.1", profile="smoke", out_dir=tmp_path, log_to_mlflow=False)
    claims = pd.read_csv(target / "claims.csv")
    assert set(claims.reading) == {PRIMARY}
    readme = (target / "README.md").read_text()
    assert "`guard_loose`: its sweep has not finished (runs per arm: borvm 0 of 2, morvm 0 of 2, orvm 1 of 2)" in readme


def test_an_option_at_its_none_default_leaves_the_job_hash_as_before():
    """tracking.OPTIONAL_KEYS added after runs were stored: at None they are not part of a job's
    identity (the stored runs stay FINISHED for the sweep), set they are."""
    from sbrl import tracking

    cfg = app.compose_job(["experiment=fig_5_5", "profile=smoke"])
    before = OmegaConf.create(tracking.job_config(cfg))  # as a config without the new options
    for key in ("transfer_tasks", "task_episodes"):
        del before.agent[key]
    assert tracking.config_hash(cfg) == tracking.config_hash(before)
    with_tasks = app.compose_job(["experiment=fig_5_5", "profile=smoke", "agent.transfer_tasks=[[4,2]]"])
    assert tracking.config_hash(with_tasks) != tracking.config_hash(cfg)
