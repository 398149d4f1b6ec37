"""The command line ``python -m sbrl``: its own --help page, and bad input reported on one
line (naming the key or value) with exit status 2 before any run is created.

The expected experiments and arms are read from the config tree here, as the help and the
arm check read them: an experiment is a file conf/experiment/<name>.yaml, its arms the files
conf/arm/<name>/*.yaml.
"""

from __future__ import annotations

import re

import pytest
from omegaconf import OmegaConf

from conftest import REPO, job_runs, run_cli, store_uri
from sbrl.config import PROFILES

CONF = REPO / "conf"
EXPERIMENTS = sorted(path.stem for path in (CONF / "experiment").glob("*.yaml"))


def readings(experiment: str):
    """The readings the experiment's sweep runs (its hydra.sweeper.params.reading)."""
    return str(OmegaConf.load(CONF / "experiment" / f"{experiment}.yaml").hydra.sweeper.params.reading).split(",")


def arms(experiment: str):
    """The experiment's arms as ``arm=`` values (fig_3_1/orvm, ...)."""
    return sorted(f"{experiment}/{path.stem}" for path in (CONF / "arm" / experiment).glob("*.yaml"))


def all_job_runs(uri: str, tmp_path):
    """Every job run of every experiment in the store (none if the store was never made)."""
    from mlflow.tracking import MlflowClient

    if not (tmp_path / "mlflow.db").exists():
        return []
    return [run for exp in MlflowClient(tracking_uri=uri).search_experiments() for run in job_runs(uri, exp.name)]


# --------------------------------------------------------------------------------------
# Bad input: one line naming the key or value, exit status 2, no run
# --------------------------------------------------------------------------------------
BAD_INPUT = [
    (["experiment=fig_3_1", "fa.gamma=-1"], ["fa.gamma"]),
    (["experiment=fig_3_1", "env=nosuchenv"], ["nosuchenv"]),
    (["experiment=fig_3_1", "seed=abc"], ["seed", "'abc'", "integer"]),
    # numpy's seed sequences refuse a negative seed (after the run was created, it used to
    # FAIL); the store reads seeds back as 64-bit integers (sbrl.seeding.MAX_SEED)
    (["experiment=fig_3_1", "seed=-1"], ["seed", "(got -1)"]),
    (["experiment=fig_3_1", f"seed={2**63}"], ["seed", f"(got {2**63})"]),
    (["-m", "experiment=fig_3_1", "profile=smoke", "seed=0,-1"], ["seed", "(got -1)"]),
    # a reading of another figure (it used to be skipped without a word) lists the experiment's
    (["experiment=fig_3_1", "reading=nn_reinit"], ["reading", "'nn_reinit'", "fig_3_1", *readings("fig_3_1")]),
    (["-m", "experiment=fig_3_1", "profile=smoke", "reading=primary,nn_reinit"], ["'nn_reinit'", *readings("fig_3_1")]),
    (["experiment=fig_3_1", "reading=nosuch"], ["'nosuch'", *readings("fig_3_1")]),
    (["experiment=fig_3_1", "fa.gamma=abc"], ["fa.gamma", "'abc'", "number"]),
    (["experiment=fig_3_1", "fa.gama=0.1"], ["fa.gama"]),
    ([], ["experiment"]),
    (["experiment=fig_9_9"], ["fig_9_9"]),
    (["experiment=fig_3_1", "profile=huge"], ["profile"]),
    (["-m", "experiment=fig_3_1", "seed=0,1", "fa.buffer_size=-3"], ["fa.buffer_size"]),
    (["experiment=fig_3_3", "fa.beta_memory=0.5"], ["fa.beta_memory"]),
    # An arm that does not exist, or one of another figure (which used to start a run of
    # fig-3.1 with fig-4.3's method and end it FAILED), lists the experiment's own arms.
    (["experiment=fig_3_1", "arm=fig_3_1/xrvm"], ["arm", "'fig_3_1/xrvm'", *arms("fig_3_1")]),
    (["experiment=fig_3_1", "arm=fig_4_3/rvm"], ["arm", "'fig_4_3/rvm'", "fig_4_3", *arms("fig_3_1")]),
    (["-m", "experiment=fig_3_1", "arm=fig_3_1/orvm,fig_3_1/nosuch"], ["'fig_3_1/nosuch'", *arms("fig_3_1")]),
    (["-m", "experiment=fig_3_1", "profile=smoke", "arm=fig_3_1/orvm,fig_4_3/rvm"], ["'fig_4_3/rvm'", "fig_4_3"]),
    # chapter 5: an unknown action search, a bad batch, a goal the arm cannot reach
    (["experiment=fig_5_5", "agent.search=newton"], ["agent.search", "'newton'", "rv_sampling"]),
    (["experiment=fig_5_5", "agent.batch=0"], ["agent.batch"]),
    (["experiment=fig_5_5", "+env.kwargs.goals=[[30,0]]"], ["env.kwargs", "(30.0, 0.0)", "workspace"]),
    (["experiment=fig_5_7", "agent.transfer_tasks=[[30,0]]"], ["agent.transfer_tasks", "(30.0, 0.0)", "workspace"]),
]


@pytest.mark.parametrize("args,names", BAD_INPUT, ids=[" ".join(a) or "no-experiment" for a, _ in BAD_INPUT])
def test_bad_input_is_one_line_error_and_creates_no_run(args, names, tmp_path):
    uri = store_uri(tmp_path)
    result = run_cli(args, uri, tmp_path, timeout=120)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("sbrl: error: ")
    for name in names:
        assert name in lines[0]
    assert result.returncode == 2
    assert all_job_runs(uri, tmp_path) == []


#: The groups whose unknown option Hydra reports with the group's options (an unknown
#: reading or arm is sbrl's own error, listing the experiment's, above).
GROUPS = sorted(path.name for path in CONF.iterdir() if path.is_dir() and path.name not in ("arm", "reading", "hydra"))


@pytest.mark.parametrize("group", GROUPS)
def test_an_unknown_option_lists_the_groups_options_without_its_schemas(group):
    """A schema (``env_schema``) is the base of the option files, not an option to choose."""
    from sbrl import app

    args = [f"{group}=nosuch"] if group == "experiment" else ["experiment=fig_3_1", f"{group}=nosuch"]
    with pytest.raises(app.ConfigError) as raised:
        app.compose_job(args)
    (line,) = str(raised.value).splitlines()
    listed = line.split(f"available {group} options: ")[1].rstrip(")").split(", ")
    assert "nosuch" in line and "_schema" not in line
    assert set(path.stem for path in (CONF / group).glob("*.yaml")) <= set(listed)


def test_a_reading_of_the_experiment_that_leaves_an_arm_unchanged_still_skips(tracking_store):
    """fig-4.3's nn_reinit reading changes its NN arm only: its RVM job is skipped, no run."""
    from sbrl import app

    assert "nn_reinit" in readings("fig_4_3")
    assert app.run_job(app.compose_job(["experiment=fig_4_3", "profile=smoke", "arm=fig_4_3/rvm",
                                        "reading=nn_reinit"])) is None
    assert job_runs(tracking_store, "fig-4.3") == []


def test_both_tools_take_an_experiment_by_its_figure_id_or_its_name(tmp_path, monkeypatch):
    """``experiment=fig-3.1`` (the MLflow experiment's and the report's name) runs fig_3_1, and
    ``python -m sbrl.report fig_3_1`` renders fig-3.1, for every experiment."""
    from sbrl import app, report

    for experiment in EXPERIMENTS:
        figure = str(OmegaConf.load(CONF / "experiment" / f"{experiment}.yaml").figure)
        assert app.experiment_named(figure) == app.experiment_named(experiment) == experiment
        assert report.figure_id(experiment) == report.figure_id(figure) == figure
    assert app._experiments_by_name(["-m", "experiment=table-4.1,box2d-practice", "seed=1"]) == [
        "-m", "experiment=table_4_1,box2d_practice", "seed=1"]
    uri = store_uri(tmp_path)
    result = run_cli(["experiment=fig-3.1", "profile=smoke", "arm=fig_3_1/orvm"], uri, tmp_path)
    assert result.returncode == 0, result.stderr[-2000:]
    assert [r.info.status for r in job_runs(uri, "fig-3.1")] == ["FINISHED"]
    page = run_cli(["experiment=box2d-practice", "--help"], uri, tmp_path)
    assert page.returncode == 0 and "usage: python -m sbrl experiment=box2d_practice" in page.stdout, page.stderr

    from sbrl.report.__main__ import main

    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    out = tmp_path / "smoke-reports"
    assert main(["fig_3_1", "--profile", "smoke", "--no-mlflow", "--out", str(out), "--allow-incomplete"]) == 0
    assert (out / "fig-3.1" / "claims.csv").is_file()


def test_an_unknown_figure_is_a_one_line_error_before_any_report(tmp_path, monkeypatch, capsys):
    from sbrl.report.__main__ import main

    monkeypatch.setenv("MLFLOW_TRACKING_URI", store_uri(tmp_path))
    out = tmp_path / "smoke-reports"
    assert main(["fig_3_1", "fig-9.9", "--profile", "smoke", "--no-mlflow", "--out", str(out)]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("sbrl.report: error: unknown figure 'fig-9.9'") and "fig-3.1" in line
    assert not out.exists()


def test_every_experiment_defaults_to_and_sweeps_its_own_arms():
    """The experiments' own choices pass the arm check (conf/arm/<experiment>/)."""
    from sbrl import app

    for experiment in EXPERIMENTS:
        spec = OmegaConf.load(CONF / "experiment" / f"{experiment}.yaml")
        assert app.arms_of(experiment) == sorted(arms(experiment), key=app._natural)
        assert app.default_arm(experiment) in arms(experiment)
        for arm in str(spec.hydra.sweeper.params.arm).split(","):
            app.check_arm(experiment, arm)


# --------------------------------------------------------------------------------------
# --help
# --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def help_page(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("help")
    result = run_cli(["--help"], store_uri(tmp_path), tmp_path, timeout=120)
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_help_lists_every_experiment_with_its_arms(help_page):
    assert "powered by Hydra" not in help_page
    assert "_schema" not in help_page
    lines = help_page.splitlines()
    for experiment in EXPERIMENTS:
        start = next(i for i, line in enumerate(lines) if line.split()[:1] == [experiment])
        arms_line = next(line for line in lines[start:] if line.strip().startswith("arms:"))
        listed = arms_line.split()[1:]
        assert sorted(f"{experiment}/{arm.rstrip('*')}" for arm in listed) == arms(experiment)
        assert sum(arm.endswith("*") for arm in listed) == 1  # the default
    for name in (*PROFILES, *(path.stem for path in (CONF / "hydra" / "launcher").glob("*.yaml"))):
        assert re.search(rf"^  {name}\b", help_page, re.M), name
    for option in ("force=true", "seed=", "--cfg job", "-m", "--hydra-help"):
        assert option in help_page


def test_help_examples_name_existing_experiments_and_arms(help_page):
    examples = help_page.split("examples:")[1]
    for experiment in re.findall(r"experiment=(\w+)", examples):
        assert experiment in EXPERIMENTS
    for arm in re.findall(r"arm=(\w+/\w+)", examples):
        assert arm in arms(arm.split("/")[0])


def test_short_help_experiment_help_and_hydra_help(help_page, tmp_path):
    uri = store_uri(tmp_path)
    assert run_cli(["-h"], uri, tmp_path).stdout == help_page

    page = run_cli(["experiment=fig_3_1", "profile=smoke", "--help"], uri, tmp_path)
    assert page.returncode == 0, page.stderr
    for arm in arms("fig_3_1"):
        assert re.search(rf"^  {arm.split('/')[1]}\*? ", page.stdout, re.M), arm
    sweep = OmegaConf.load(CONF / "experiment" / "fig_3_1.yaml").hydra.sweeper.params.arm
    assert f"arm={sweep}" in page.stdout
    assert "profile=smoke: 18 jobs" in page.stdout  # 3 arms x 2 smoke seeds x 3 readings
    for reading in ("primary", "guard_loose", "iterations_1000"):
        assert re.search(rf"^  {reading}\s", page.stdout, re.M), reading

    hydra_help = run_cli(["--hydra-help"], uri, tmp_path)
    assert hydra_help.returncode == 0 and "Hydra" in hydra_help.stdout
    assert all_job_runs(uri, tmp_path) == []
