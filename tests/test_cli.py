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
