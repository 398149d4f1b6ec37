"""The core continuous actions among the final RVs of the octopus-arm agent (Figure 5.6).

Nothing is trained: for every seed of fig-5.5's RV-sampling arm (same profile, primary
reading) the job loads the final FA (``target.npz``) and

1. takes the actions of its relevance vectors (the last 30 input columns: ``action[3c + j]``
   is muscle j of compartment c, j = dorsal, transverse, ventral) and counts the RVs, the
   exactly distinct RV actions (RV sampling's candidates, eq. 5.2) and the distinct
   **patterns**: two actions are "the same action" when no activation differs by more than
   :data:`TOLERANCE` (max-abs difference), grouped by single linkage (a chain of such pairs is
   one pattern; :func:`group_patterns`). Each pattern is named by its full contractions, the
   compartments whose mean activation is at least :data:`FULL` (:func:`pattern_name`, e.g.
   "dorsal 1-10 full");
2. rolls the greedy policy out from the start pose (RV sampling, no exploration; at most
   ``max_steps`` steps), drawing the arm (``render_mode="rgb_array"``): the steps to the goal,
   the pattern of every greedy action, and every :data:`FRAME_EVERY`-th frame (2 × 2 pixel
   blocks averaged, uint8) are logged (``rollout.npz``);
3. does the same for each learning-stage snapshot fig-5.5 logged (``target_ep<e>.npz``, the
   FA after episode e), as ``rollout_ep<e>.npz`` — the report animates them (``learning.gif``).

C-5.6-core-actions ("21 RVs … repeat the two actions") is read as two conditions over seeds:
a few patterns, a mean of at most :data:`FEW` distinct patterns per run, and a small RV set,
a mean of at most :data:`SMALL` RVs (twice the text's 21), and at least one pattern (a run
that kept no RV shows no core action). The claim is decided by the smallest margin (1 −
mean/limit for the first two, mean patterns − 1 for the last) against ``>= 0`` (CATALOGUE.md).
"""

from __future__ import annotations

import io
import re
import tempfile
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np

CLAIMS = ("C-5.6-core-actions",)
MUSCLES = ("dorsal", "transverse", "ventral")
N_COMPARTMENTS = 10
ACTION_DIM = 3 * N_COMPARTMENTS
#: "the same action": every activation within this of the other's (max-abs difference)
TOLERANCE = 0.1
#: a muscle counts as fully contracted in a pattern at this mean activation or more
FULL = 0.8
PAPER_RVS, PAPER_PATTERNS = 21, 2  # "21 RVs are achieved, and they repeat the two actions" (§5.3)
#: "a few" distinct patterns: a mean over runs of at most FEW
FEW = 5
#: a "small" RV set: a mean over runs of at most twice the text's 21
SMALL = 2 * PAPER_RVS
FRAME_EVERY = 5     # a frame every 5 steps (and the first and last)
PIXEL_BLOCK = 2     # frames averaged over 2 x 2 pixel blocks (480 -> 240 px)
MAX_SHOWN = 6       # pattern grids drawn in the figure (the most frequent first)
GIF_FRAMES_PER_STAGE = 60
STAGE_MODEL = re.compile(r"^target_ep(\d+)\.npz$")


# ----- patterns ------------------------------------------------------------------------
def group_patterns(actions: np.ndarray, tolerance: float = TOLERANCE) -> np.ndarray:
    """Pattern index of each row of ``actions`` (k, d): rows whose max-abs difference is at most
    ``tolerance`` are the same action, and patterns are the connected groups (single linkage).
    Patterns are numbered by size, largest first (ties: first occurrence)."""
    from scipy.sparse.csgraph import connected_components

    if len(actions) == 0:
        return np.zeros(0, dtype=int)
    A = np.asarray(actions, dtype=float).reshape(len(actions), -1)
    distance = np.abs(A[:, None, :] - A[None, :, :]).max(axis=2)
    _, raw = connected_components(distance <= tolerance + 1e-12, directed=False)
    groups = np.unique(raw)
    sizes = np.array([(raw == g).sum() for g in groups])
    first = np.array([np.flatnonzero(raw == g)[0] for g in groups])
    order = groups[np.lexsort((first, -sizes))]
    relabel = {int(g): i for i, g in enumerate(order)}
    return np.array([relabel[int(g)] for g in raw], dtype=int)


def pattern_centres(actions: np.ndarray, labels: np.ndarray):
    """(centres (P, d): each pattern's mean action, counts (P,))."""
    A = np.asarray(actions, dtype=float)
    if len(labels) == 0:
        return np.zeros((0, A.shape[-1] if A.ndim == 2 else ACTION_DIM)), np.zeros(0, dtype=int)
    A = A.reshape(len(labels), -1)
    n = int(labels.max()) + 1
    centres = np.array([A[labels == p].mean(axis=0) for p in range(n)])
    return centres, np.bincount(labels, minlength=n)


def _ranges(compartments: List[int]) -> str:
    """[1, 2, 3, 7] -> "1-3, 7" (1-based compartments)."""
    out, start = [], None
    for i, c in enumerate(compartments):
        if start is None:
            start = c
        if i + 1 == len(compartments) or compartments[i + 1] != c + 1:
            out.append(f"{start}" if start == c else f"{start}-{c}")
            start = None
    return ", ".join(out)


def pattern_name(action: np.ndarray, full: float = FULL) -> str:
    """The muscles a pattern contracts fully: "dorsal 1-10 full", "dorsal 1-4 full; ventral 6-10
    full"; "no full contraction" if none reaches ``full``."""
    grid = np.asarray(action, dtype=float).reshape(N_COMPARTMENTS, 3)
    parts = []
    for j, muscle in enumerate(MUSCLES):
        on = [c + 1 for c in range(N_COMPARTMENTS) if grid[c, j] >= full]
        if on:
            parts.append(f"{muscle} {_ranges(on)} full")
    return "; ".join(parts) if parts else "no full contraction"


def patterns_of(model) -> Dict[str, np.ndarray]:
    """The RV actions of an FA and their patterns (the arrays of ``patterns.npz``)."""
    rv = np.asarray(getattr(model, "relevance_vectors_", np.zeros((0, ACTION_DIM))), dtype=float)
    actions = rv[:, -ACTION_DIM:] if len(rv) else np.zeros((0, ACTION_DIM))
    labels = group_patterns(actions)
    centres, counts = pattern_centres(actions, labels)
    names = np.array([pattern_name(c) for c in centres], dtype=str) if len(centres) else np.zeros(0, dtype="<U1")
    return {"rv_actions": actions, "labels": labels, "centres": centres, "counts": counts, "names": names,
            "n_distinct": np.array(len(np.unique(actions, axis=0)) if len(actions) else 0),
            "tolerance": np.array(TOLERANCE)}


# ----- the greedy rollout ----------------------------------------------------------------
def _downsample(frame: np.ndarray, block: int = PIXEL_BLOCK) -> np.ndarray:
    h, w = (frame.shape[0] // block) * block, (frame.shape[1] // block) * block
    f = frame[:h, :w].reshape(h // block, block, w // block, block, -1).mean(axis=(1, 3))
    return np.round(f).astype(np.uint8)


def rollout(env_cfg, model, max_steps: int, patterns: Dict[str, np.ndarray]) -> Dict[str, np.ndarray]:
    """The greedy policy of ``model`` (RV sampling, no exploration) from the start pose for at
    most ``max_steps`` steps, drawn: steps, reached, frames, their steps, node positions, and
    the pattern of each greedy action (−1: no RVs, the box centre)."""
    import gymnasium as gym

    from sbrl.action_search import ActionBox, RVSampling
    from sbrl.agents.common import as_state

    kwargs = dict(env_cfg.get("kwargs") or {})
    env = gym.make(str(env_cfg.id), disable_env_checker=True, render_mode="rgb_array", **kwargs).unwrapped
    search = RVSampling(ActionBox.from_space(env.action_space))
    lookup = {row.tobytes(): int(p) for row, p in zip(patterns["rv_actions"], patterns["labels"])}
    s = as_state(env.reset(seed=0)[0])
    frames, frame_steps = [_downsample(env.render())], [0]
    positions, chosen = [env.node_positions()], []
    reached, steps = False, 0
    for t in range(1, int(max_steps) + 1):
        a = np.asarray(search.select(model, s), dtype=float)
        chosen.append(lookup.get(a.tobytes(), -1))
        obs, _, terminated, _, _ = env.step(a)
        s, steps = as_state(obs), t
        positions.append(env.node_positions())
        reached = bool(terminated)
        if t % FRAME_EVERY == 0 or reached or t == max_steps:
            frames.append(_downsample(env.render()))
            frame_steps.append(t)
        if reached:
            break
    env.close()
    return {"frames": np.stack(frames), "frame_steps": np.array(frame_steps), "steps": np.array(steps),
            "reached": np.array(reached), "positions": np.array(positions, dtype=np.float32),
            "chosen_pattern": np.array(chosen, dtype=int), "goal": np.asarray(env.goal, dtype=float)}


def switches(chosen: np.ndarray) -> int:
    """How often the greedy action's pattern changes from one step to the next."""
    chosen = np.asarray(chosen)
    return int((chosen[1:] != chosen[:-1]).sum()) if len(chosen) > 1 else 0


# ----- the job -------------------------------------------------------------------------
def _log_npz_compressed(run, name: str, **arrays) -> None:
    """``<name>.npz``, compressed (the frames are mostly background), among the artifacts."""
    from sbrl import tracking

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{name}.npz"
        np.savez_compressed(path, **{k: np.asarray(v) for k, v in arrays.items()})
        tracking.with_retry(run.client.log_artifact, run.run_id, str(path))


def stage_episodes(run_id: str) -> List[int]:
    """The episodes after which the source run logged its FA (``target_ep<e>.npz``), sorted."""
    from sbrl import tracking

    names = [Path(f.path).name for f in tracking.with_retry(tracking.client().list_artifacts, run_id)]
    return sorted(int(m.group(1)) for m in map(STAGE_MODEL.match, names) if m)


def summary(model, env_cfg, max_steps: int) -> Dict[str, Dict[str, np.ndarray]]:
    patterns = patterns_of(model)
    return {"patterns": patterns, "rollout": rollout(env_cfg, model, max_steps, patterns)}


def run(cfg, run) -> None:
    from sbrl import tracking
    from sbrl.report.selection import source_config, source_run

    source = source_run(cfg)  # fig-5.5's run of today's config of this arm, seed and reading
    source_id = source.info.run_id
    run.set_tag("sbrl.source_run", source_id)
    final = tracking.download_model(source_id, "target")
    env_cfg = source_config(cfg).env  # the arm as the agent learned it (a reading may move it)
    result = summary(final, env_cfg, int(cfg.max_steps))
    p, r = result["patterns"], result["rollout"]
    used = np.unique(r["chosen_pattern"][r["chosen_pattern"] >= 0])
    run.log_metrics(0, {"n_rv": len(p["labels"]), "n_rv_actions": float(p["n_distinct"]),
                        "n_patterns": len(p["counts"]), "greedy_steps": float(r["steps"]),
                        "greedy_reached": float(r["reached"]), "patterns_used": len(used),
                        "pattern_switches": switches(r["chosen_pattern"]),
                        "largest_pattern_share": float(p["counts"].max() / p["counts"].sum()) if len(p["counts"]) else 0.0})
    run.log_npz("patterns", **p)
    _log_npz_compressed(run, "rollout", **r)
    for episode in stage_episodes(source_id):
        model = tracking.download_model(source_id, f"target_ep{episode}")
        same = (np.array_equal(model.relevance_vectors_, final.relevance_vectors_)
                and np.array_equal(model.coef_, final.coef_) and model.intercept_ == final.intercept_)
        stage = result if same else summary(model, env_cfg, int(cfg.max_steps))  # the last stage is the final FA
        sp, sr = stage["patterns"], stage["rollout"]
        run.log_metrics(episode, {"stage_n_rv": len(sp["labels"]), "stage_n_rv_actions": float(sp["n_distinct"]),
                                  "stage_n_patterns": len(sp["counts"]), "stage_greedy_steps": float(sr["steps"]),
                                  "stage_greedy_reached": float(sr["reached"])})
        _log_npz_compressed(run, f"rollout_ep{episode}", episode=np.array(episode), **sr)


# ----- the report ----------------------------------------------------------------------
def draw_pattern(ax, action: np.ndarray, title: str):
    """Figure 5.6's grid of one action: rows dorsal / transverse / ventral, columns the
    compartments 1-10 (base to tip), the activation annotated in each cell."""
    grid = np.asarray(action, dtype=float).reshape(N_COMPARTMENTS, 3).T
    image = ax.imshow(grid, vmin=0.0, vmax=1.0, cmap="Reds", aspect="auto")
    for j in range(3):
        for c in range(N_COMPARTMENTS):
            v = grid[j, c]
            ax.text(c, j, f"{v:.2f}", ha="center", va="center", fontsize=7, color="white" if v > 0.6 else "black")
    ax.set_yticks(range(3), MUSCLES, fontsize=8)
    ax.set_xticks(range(N_COMPARTMENTS), [str(c + 1) for c in range(N_COMPARTMENTS)], fontsize=8)
    ax.set_title(title, fontsize=9)
    return image


def short_name(name: str, width: int = 62, lines: int = 2) -> str:
    """A pattern's name on at most ``lines`` lines of ``width`` (cut with "…")."""
    import textwrap

    wrapped = textwrap.wrap(str(name), width)
    if len(wrapped) > lines:
        wrapped = wrapped[:lines]
        wrapped[-1] = wrapped[-1][: width - 1] + "…"
    return "\n".join(wrapped)


def strip_indices(n: int, k: int) -> np.ndarray:
    """k indices spread evenly over 0 .. n − 1, first and last included."""
    return np.unique(np.round(np.linspace(0, n - 1, min(k, n))).astype(int)) if n else np.zeros(0, int)


def learning_gif(stages: List[Dict[str, np.ndarray]], duration_ms: int = 80, hold_ms: int = 1200) -> bytes:
    """An animated GIF of the arm at several learning stages (each stage's greedy rollout in
    turn, labelled with its episode and outcome; the last frame of each held)."""
    from PIL import Image, ImageDraw

    images, durations = [], []
    for stage in stages:
        frames = stage["frames"]
        keep = strip_indices(len(frames), GIF_FRAMES_PER_STAGE)
        episode = int(stage.get("episode", -1))
        outcome = (f"goal in {int(stage['steps'])} steps" if bool(stage["reached"])
                   else f"no goal in {int(stage['steps'])} steps")
        label = (f"after episode {episode}: " if episode >= 0 else "final: ") + outcome
        for i, k in enumerate(keep):
            image = Image.fromarray(np.asarray(frames[k], dtype=np.uint8)).convert("RGB")
            draw = ImageDraw.Draw(image)
            draw.rectangle((0, 0, image.width, 14), fill=(255, 255, 255))
            draw.text((3, 2), f"{label} (step {int(stage['frame_steps'][k])})", fill=(0, 0, 0))
            images.append(image)
            durations.append(hold_ms if i == len(keep) - 1 else duration_ms)
    if not images:
        raise ValueError("no frames to animate")
    out = io.BytesIO()
    images[0].save(out, format="GIF", save_all=True, append_images=images[1:], duration=durations, loop=0)
    return out.getvalue()


def _stage_rollouts(runs, run_id: str) -> List[Dict[str, np.ndarray]]:
    from sbrl import tracking

    names = [Path(f.path).name for f in tracking.with_retry(tracking.client().list_artifacts, run_id)]
    episodes = sorted(int(m.group(1)) for m in (re.match(r"^rollout_ep(\d+)\.npz$", n) for n in names) if m)
    return [runs.npz(run_id, f"rollout_ep{e}") for e in episodes]


def _runs_text(chosen: np.ndarray, limit: int = 12) -> str:
    """The greedy pattern sequence run-length encoded: "1 ×12, 2 ×30, 1 ×5 …" (1-based)."""
    chosen = np.asarray(chosen)
    if not len(chosen):
        return "–"
    edges = np.flatnonzero(np.diff(chosen)) + 1
    starts = np.r_[0, edges]
    lengths = np.diff(np.r_[starts, len(chosen)])
    parts = [f"{'–' if chosen[s] < 0 else chosen[s] + 1} ×{n}" for s, n in zip(starts, lengths)]
    return ", ".join(parts[:limit]) + (f", … ({len(parts)} runs)" if len(parts) > limit else "")


#: Hand-written notes on the paper runs named in PAPER_NOTES_RUNS (rendered in paper reports only).
PAPER_NOTES_RUNS = "the 10 paper runs of fig-5.5's RV-sampling arm (primary reading) of 2026-12-16"
PAPER_NOTES_COMMITS = ("c7b0cee",)
PAPER_NOTES = """\
- **Few actions, but many RVs.** The final RVs' actions reduce to 2–5 patterns per run (3.1 on
  average; the text: 2), which is the text's observation; but each fit keeps about 100 RVs
  (98.9 on average: the 100-iteration cap adds one basis per iteration, and with a kernel this
  local in states almost every added basis is kept), not 21, so C-5.6-core-actions fails on
  the size of the RV set.
- **Two patterns can reach the goal.** Seed 1's greedy arm alternates its 2 patterns and
  touches the goal in 287 steps (4 pattern switches), the behaviour the text describes
  ("alternated to curl the octopus arm"); the other 9 runs' greedy arms do not reach it in
  1000 steps, switching patterns hundreds of times (fig-5.5's notes: the agent does not learn
  the task here).
"""


def report(runs):
    import matplotlib.pyplot as plt
    import pandas as pd

    from sbrl.report import Claim, Evidence, PaperNotes, Rendered
    from sbrl.report.verdicts import margins

    frame = runs.frame.sort_values("seed").reset_index(drop=True)
    first = frame.iloc[0]
    pats = runs.npz(first.run_id, "patterns")
    final = runs.npz(first.run_id, "rollout")
    stages = _stage_rollouts(runs, first.run_id)

    # ----- the figure: the first seed's patterns, and its learned arm approaching the goal
    n_pat = len(pats["counts"])
    shown = min(n_pat, MAX_SHOWN)
    cols = 2 if shown > 1 else 1
    rows = max(1, int(np.ceil(shown / cols)))
    fig = plt.figure(figsize=(14, 2.6 * rows + 3.6), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=[2.6 * rows, 3.6])
    axes = np.atleast_1d(top.subplots(rows, cols, squeeze=False)).ravel()
    k = len(pats["labels"])
    image = None
    for i, ax in enumerate(axes):
        if i >= shown:
            ax.axis("off")
            continue
        image = draw_pattern(ax, pats["centres"][i],
                             f"pattern {i + 1} ({int(pats['counts'][i])} of {k} RVs): {short_name(pats['names'][i])}")
    for ax in axes[max(shown - cols, 0):shown]:
        ax.set_xlabel("compartment (base → tip)", fontsize=8)
    if image is not None:
        top.colorbar(image, ax=list(axes[:shown]), shrink=0.8, label="activation (1 = full contraction)")
    else:
        axes[0].text(0.5, 0.5, "no relevance vectors", ha="center", va="center", transform=axes[0].transAxes)
    more = f"; the {shown} largest drawn" if n_pat > shown else ""
    top.suptitle(f"fig-5.6: the {n_pat} distinct muscle patterns (≤ {TOLERANCE:g} apart) among {k} RVs, "
                 f"{int(pats['n_distinct'])} distinct actions (seed {first.seed}, {runs.profile}){more}", fontsize=10)
    picks = strip_indices(len(final["frames"]), 6)
    strip = np.atleast_1d(bottom.subplots(1, max(len(picks), 1), squeeze=False)).ravel()
    for ax, i in zip(strip, picks):
        ax.imshow(final["frames"][i])
        ax.set_title(f"step {int(final['frame_steps'][i])}", fontsize=8)
        ax.axis("off")
    outcome = (f"touches the goal after {int(final['steps'])} steps" if bool(final["reached"])
               else f"does not reach the goal in {int(final['steps'])} steps")
    bottom.suptitle(f"the greedy arm (RV sampling, no exploration) from the start pose {outcome}", fontsize=10)

    # ----- the data: per run, per stage, and the first seed's pattern cells
    per_run = pd.DataFrame({
        "kind": "run", "seed": frame["seed"].to_numpy(),
        "n_rv": frame["metrics.n_rv"].to_numpy(float), "n_rv_actions": frame["metrics.n_rv_actions"].to_numpy(float),
        "n_patterns": frame["metrics.n_patterns"].to_numpy(float),
        "greedy_steps": frame["metrics.greedy_steps"].to_numpy(float),
        "greedy_reached": frame["metrics.greedy_reached"].to_numpy(float),
        "patterns_used": frame["metrics.patterns_used"].to_numpy(float),
        "pattern_switches": frame["metrics.pattern_switches"].to_numpy(float)})
    history = runs.metric_history(["stage_n_rv", "stage_n_rv_actions", "stage_n_patterns", "stage_greedy_steps",
                                   "stage_greedy_reached"])
    per_stage = (history.pivot_table(index=["seed", "step"], columns="key", values="value").reset_index()
                 .rename(columns=lambda c: c.replace("stage_", "")).rename(columns={"step": "episode"})
                 .assign(kind="stage")) if not history.empty else pd.DataFrame()
    cells = pd.DataFrame([{"kind": "pattern", "seed": first.seed, "pattern": p + 1, "name": pats["names"][p],
                           "muscle": MUSCLES[j], "compartment": c + 1,
                           "activation": float(pats["centres"][p].reshape(N_COMPARTMENTS, 3)[c, j])}
                          for p in range(n_pat) for c in range(N_COMPARTMENTS) for j in range(3)])
    data = pd.concat([per_run, per_stage, cells], ignore_index=True)

    # ----- the claim
    n_rv, n_p = per_run["n_rv"].to_numpy(), per_run["n_patterns"].to_numpy()
    evidence = Evidence(
        statistic=f"the smaller relative margin of: a few patterns, 1 − (mean distinct patterns per run, ≤ "
                  f"{TOLERANCE:g} apart)/{FEW}, and a small RV set, 1 − (mean RVs per run)/{SMALL} (twice the "
                  f"text's {PAPER_RVS}), and at least one pattern, mean patterns − 1",
        samples=(np.column_stack([n_p, n_rv]),),
        # ... and at least one pattern: an agent that kept no RV has no core actions to show
        fn=lambda r: margins((r[:, 0].mean() / FEW, "<=", 1.0), (r[:, 1].mean() / SMALL, "<=", 1.0),
                             (r[:, 0].mean(), ">=", 1.0)))
    claim = Claim(CLAIMS[0], f"{PAPER_RVS} RVs whose actions repeat {PAPER_PATTERNS} muscle patterns",
                  f"mean {n_rv.mean():.1f} RVs, {per_run['n_rv_actions'].mean():.1f} distinct actions, "
                  f"{n_p.mean():.1f} distinct patterns", evidence=evidence,
                  note=f"per run (seed: RVs / patterns): "
                       + ", ".join(f"{int(s)}: {int(a)}/{int(b)}" for s, a, b in zip(per_run.seed, n_rv, n_p)))

    files = {}
    gif_stages = stages or [final]
    files["learning.gif"] = learning_gif(gif_stages)
    return Rendered(figure=fig, data=data, claims=[claim], files=files,
                    notes=notes(runs, per_run, per_stage, pats, final, first.seed, len(gif_stages)),
                    paper_notes=PaperNotes(PAPER_NOTES, runs=PAPER_NOTES_RUNS, commits=PAPER_NOTES_COMMITS))


def _steps_text(steps: float, reached: float) -> str:
    return f"{steps:.0f}" if reached else f"– (not in {steps:.0f})"


def notes(runs, per_run, per_stage, pats, final, seed, n_gif) -> str:
    max_steps = runs.param("max_steps")
    lines = ["## Per run", "",
             f"RV actions of each run's final FA; \"the same action\": every activation within {TOLERANCE:g} "
             f"(max-abs difference), single linkage. Greedy: RV sampling from the start pose, at most {max_steps} "
             "steps.", "",
             "| seed | RVs | distinct actions | distinct patterns | greedy steps to the goal | patterns the greedy arm "
             "uses | pattern switches |", "|---|---|---|---|---|---|---|"]
    for r in per_run.itertuples(index=False):
        lines.append(f"| {r.seed} | {r.n_rv:.0f} | {r.n_rv_actions:.0f} | {r.n_patterns:.0f} | "
                     f"{_steps_text(r.greedy_steps, r.greedy_reached)} | {r.patterns_used:.0f} | "
                     f"{r.pattern_switches:.0f} |")
    lines += ["", f"## The patterns of seed {seed}", "",
              f"Named by their full contractions (mean activation ≥ {FULL:g}).", "",
              "| pattern | RVs | name |", "|---|---|---|"]
    lines += [f"| {p + 1} | {int(c)} | {name} |" for p, (c, name) in enumerate(zip(pats["counts"], pats["names"]))]
    lines += ["", f"The greedy arm's patterns step by step (pattern ×steps): {_runs_text(final['chosen_pattern'])}."]
    if not per_stage.empty:
        lines += ["", "## Learning stages", "",
                  "The FA fig-5.5 logged after these episodes, rolled out greedily the same way.", "",
                  "| after episode | runs | mean RVs | mean distinct patterns | greedy arm reaches the goal | mean "
                  "steps when it does |", "|---|---|---|---|---|---|"]
        for episode, g in per_stage.groupby("episode"):
            hit = g[g.greedy_reached > 0]
            steps = f"{hit.greedy_steps.mean():.0f}" if len(hit) else "–"
            lines.append(f"| {int(episode)} | {len(g)} | {g.n_rv.mean():.1f} | {g.n_patterns.mean():.1f} | "
                         f"{len(hit)} of {len(g)} | {steps} |")
    lines += ["", f"[learning.gif](learning.gif): the greedy arm of seed {seed} at "
                  f"{n_gif} learning stage{'s' if n_gif != 1 else ''} (every {FRAME_EVERY}th step).", "",
              "![the arm at several learning stages](learning.gif)"]
    return "\n".join(lines)
