"""fig-5.6: the muscle patterns among the RV actions, and the report's extra files (learning.gif).

The pattern grouping is checked on hand-made actions; the report end to end on a store with
the smoke runs of fig-5.6 (and the fig-5.5 runs it analyses).
"""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest

from experiments import fig_5_6
from sbrl import app, report, tracking
from test_harness import smoke_store as fill_smoke_store


def two_patterns(rng, n=(7, 5), noise=0.03):
    """Actions around a full dorsal contraction and an s-shape (dorsal near the base, ventral
    near the tip), each activation moved by at most ``noise``."""
    dorsal = np.zeros((10, 3))
    dorsal[:, 0] = 0.95
    s_shape = np.zeros((10, 3))
    s_shape[:5, 0], s_shape[5:, 2], s_shape[:, 1] = 0.9, 0.9, 0.3
    base = np.vstack([np.repeat(dorsal.reshape(1, 30), n[0], 0), np.repeat(s_shape.reshape(1, 30), n[1], 0)])
    return np.clip(base + rng.uniform(-noise, noise, base.shape), 0, 1)


def test_two_noisy_patterns_are_two_patterns():
    rng = np.random.default_rng(0)
    actions = two_patterns(rng)
    order = rng.permutation(len(actions))
    labels = fig_5_6.group_patterns(actions[order])
    assert sorted(np.bincount(labels)) == [5, 7]
    assert np.bincount(labels)[0] == 7  # numbered by size, largest first
    truth = (order >= 7).astype(int)  # rows 0-6 dorsal, 7-11 s-shape
    assert len({(a, b) for a, b in zip(truth, labels)}) == 2  # the grouping is the truth's
    centres, counts = fig_5_6.pattern_centres(actions[order], labels)
    names = [fig_5_6.pattern_name(c) for c in centres]
    assert names == ["dorsal 1-10 full", "dorsal 1-5 full; ventral 6-10 full"]
    assert list(counts) == [7, 5]
    # exact duplicates only when the tolerance is 0: every noisy action is its own pattern
    assert len(np.unique(fig_5_6.group_patterns(actions, tolerance=0.0))) == len(actions)


def test_single_linkage_chains_and_the_tolerance_is_inclusive():
    a = np.zeros((3, 30))
    a[1] += 0.1   # 0.1 from the first: the same action (max-abs difference <= 0.1)
    a[2] += 0.2   # 0.2 from the first, 0.1 from the second: chained into the same pattern
    assert list(fig_5_6.group_patterns(a)) == [0, 0, 0]
    a[2] += 0.05  # now 0.15 from the second: a pattern of its own
    assert list(fig_5_6.group_patterns(a)) == [0, 0, 1]
    assert fig_5_6.group_patterns(np.zeros((0, 30))).shape == (0,)


def test_pattern_names_and_run_lengths():
    released = np.zeros(30)
    assert fig_5_6.pattern_name(released) == "no full contraction"
    a = np.zeros((10, 3))
    a[[0, 1, 2, 6], 1] = 0.8  # the threshold itself counts as full
    assert fig_5_6.pattern_name(a.ravel()) == "transverse 1-3, 7 full"
    assert fig_5_6._runs_text(np.array([0, 0, 1, 1, 1, 0])) == "1 ×2, 2 ×3, 1 ×1"
    assert fig_5_6.switches(np.array([0, 0, 1, 1, 1, 0])) == 2


def test_learning_gif_is_an_animation_of_every_stage():
    from PIL import Image

    frames = np.stack([np.full((24, 24, 3), 60 * i, dtype=np.uint8) for i in range(4)])  # distinct frames
    stage = {"frames": frames, "frame_steps": np.array([0, 5, 10, 12]), "steps": np.array(12),
             "reached": np.array(True)}
    gif = fig_5_6.learning_gif([dict(stage, episode=np.array(1)), dict(stage, episode=np.array(200))])
    image = Image.open(io.BytesIO(gif))
    assert image.format == "GIF" and image.n_frames == 8 and image.info.get("loop") == 0


def test_report_files_are_checked():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure()
    try:
        assert report.Rendered(fig, pd.DataFrame(), []).files == {}
        for bad in ("figure.png", "README.md", "../x.gif", "sub/x.gif", ""):
            with pytest.raises(ValueError):
                report.report_files(report.Rendered(fig, pd.DataFrame(), [], files={bad: b"x"}))
        with pytest.raises(TypeError):
            report.report_files(report.Rendered(fig, pd.DataFrame(), [], files={"x.gif": "text"}))
    finally:
        plt.close(fig)


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """The smoke runs of fig-5.6 (seeds 0 and 1) and of the fig-5.5 agents they analyse."""
    return fill_smoke_store(tmp_path_factory.mktemp("store-5-6"), ["fig_5_6"])


def test_job_logs_patterns_and_the_rollout_of_every_stage(store, monkeypatch):
    monkeypatch.setenv("MLFLOW_TRACKING_URI", store)
    run = tracking.find_job_run("fig-5.6", "rv_sampling", 0, "smoke")
    source = tracking.find_job_run("fig-5.5", "rv_sampling", 0, "smoke")
    assert run is not None and source is not None
    assert run.data.tags["sbrl.source_run"] == source.info.run_id
    names = {f.path for f in tracking.client().list_artifacts(run.info.run_id)}
    stages = fig_5_6.stage_episodes(source.info.run_id)
    n_episodes = int(float(source.data.params["agent.n_episodes"]))
    assert stages[0] == 1 and stages[-1] == n_episodes  # fig-5.5 logs the first and the last stage
    assert {"patterns.npz", "rollout.npz"} | {f"rollout_ep{e}.npz" for e in stages} <= names
    patterns = tracking.download_npz(run.info.run_id, "patterns")
    assert len(patterns["labels"]) == run.data.metrics["n_rv"] == source.data.metrics["n_rv"]
    assert run.data.metrics["n_rv_actions"] == source.data.metrics["n_rv_actions"]
    rollout = tracking.download_npz(run.info.run_id, "rollout")
    assert rollout["frames"].dtype == np.uint8 and rollout["frames"].shape[1:] == (240, 240, 3)
    assert rollout["frame_steps"][0] == 0 and rollout["frame_steps"][-1] == rollout["steps"]
    assert len(rollout["chosen_pattern"]) == rollout["steps"]


def test_report_writes_learning_gif_beside_the_figure(store, tmp_path, monkeypatch):
    from PIL import Image

    monkeypatch.setenv("MLFLOW_TRACKING_URI", store)
    target = report.render("fig-5.6", profile="smoke", out_dir=tmp_path)
    gif = target / "learning.gif"
    assert gif.stat().st_size > 0 and (target / "figure.png").stat().st_size > 0
    with Image.open(gif) as image:
        assert image.format == "GIF" and image.n_frames > 1
    readme = (target / "README.md").read_text()
    assert "[learning.gif](learning.gif)" in readme
    claims = pd.read_csv(target / "claims.csv")
    # one row per reading (the store has fig-5.5's agents under two; fig-5.6 reads each)
    assert list(claims.reading) == app.readings_of("fig_5_6")[:2] and set(claims.claim_id) == {"C-5.6-core-actions"}
    assert claims.verdict[0] in ("holds", "fails", "inconclusive")
    client = tracking.client()
    exp = client.get_experiment_by_name("fig-5.6")
    (rendered,) = client.search_runs([exp.experiment_id], filter_string="tags.`sbrl.kind` = 'report'")
    assert "learning.gif" in {f.path for f in client.list_artifacts(rendered.info.run_id)}
