"""Reports rendered from MLflow alone: ``python -m sbrl.report fig-3.1`` (``make report``).

For one figure, the report

1. loads the FINISHED job runs of the figure's MLflow experiment for one profile
   (:func:`load_runs`; ``paper`` unless ``--profile smoke`` is asked for: there is no
   fallback from one scale to the other),
2. calls ``report(runs)`` of the figure's experiment module, which returns the figure, the
   tidy data it plots and the checked claims (:class:`Rendered`),
3. writes ``<out>/<figure>/figure.png``, ``data.csv``, ``claims.csv`` and ``README.md``
   (and any other files the report returns, :attr:`Rendered.files`, e.g. an animation),
   logs the same files to the figure's MLflow experiment as a run tagged
   ``sbrl.kind=report``, and rewrites ``<out>/README.md``, the table of every claim of
   every figure rendered there at that scale.

Where reports go (:func:`output_dir`):

- ``reports/`` (committed) only ever receives paper-scale reports. A figure with no FINISHED
  paper runs is not rendered: its committed report stays as it is and the renderer says so
  in one line (:class:`NoRuns`). ``reports/README.md`` lists paper rows only.
- Smoke reports go to ``outputs/smoke-reports/`` (the default for ``profile="smoke"``, with
  its own index). A smoke render into ``reports/``, or into any directory that holds a
  paper-scale report, is refused (:class:`OutDirRefused`).

Notes: ``Rendered.notes`` are formatted from the runs (or state the protocol without counts)
and are shown at every scale; ``Rendered.paper_notes`` (:class:`PaperNotes`) are hand-written
about particular paper runs, which they name, and are rendered only in paper reports.

Plotting never trains: everything a figure shows comes from logged metrics and ``.npz``
artifacts, so a figure can be redrawn (restyled, or with another band) without a rerun.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import shlex
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np
import pandas as pd

from sbrl import REPO_ROOT
from sbrl import tracking
from sbrl.config import PRIMARY  # the reading each report argues for
from sbrl.report.selection import PILOT_SEEDS_FROM, Expected, LeftOut, select
from sbrl.report.verdicts import SEEDS_BOUND, Evidence, Threshold, decide, thresholds  # noqa: F401  (Evidence: re-exported)

log = logging.getLogger(__name__)

REPORTS_DIR = REPO_ROOT / "reports"  # committed; paper-scale reports only
SMOKE_REPORTS_DIR = REPO_ROOT / "outputs" / "smoke-reports"
CATALOGUE = REPO_ROOT / "CATALOGUE.md"  # the claims catalogue: figures, parameters, claim ids
PROFILES = ("paper", "smoke")
CLAIM_COLUMNS = ["claim_id", "reading", "primary", "extra_seeds", "dissertation", "measured", "statistic", "value",
                 "ci_low", "ci_high", "threshold", "verdict", "seeds_needed", "holds", "scale", "runs", "note"]


# --------------------------------------------------------------------------------------
# What an experiment's report() returns
# --------------------------------------------------------------------------------------
@dataclass
class Claim:
    """One claim of the dissertation (id C-<figure>-<name>), checked.

    ``evidence`` (:class:`sbrl.report.verdicts.Evidence`): the statistic over the runs that
    decides it, against the claim's threshold in CATALOGUE.md, with a 95% interval over
    seeds (holds / fails / inconclusive). ``holds`` is then ignored. Without evidence (the
    runs cannot decide it: say why in ``note``) ``holds`` is None and the verdict undecided.
    """

    claim_id: str
    dissertation: str
    measured: str
    holds: Optional[bool] = None
    note: str = ""
    evidence: Optional["Evidence"] = None


@dataclass(frozen=True)
class PaperNotes:
    """Hand-written notes on particular paper-scale runs (what was found, why a claim fails).

    Rendered only in a paper report, never at smoke scale, under a line naming the runs they
    were written for (``runs``) beside the runs actually rendered, so that numbers quoted in
    ``text`` can be told apart from the data above them. ``commits``: the ``sbrl.git_commit``
    tags (prefixes) of the runs they describe, when known; if the rendered runs are of other
    commits, the report says that the notes may be out of date.
    """

    text: str
    runs: str
    commits: Tuple[str, ...] = ()


@dataclass
class Rendered:
    figure: "object"  # a matplotlib Figure
    data: pd.DataFrame
    claims: List[Claim]
    #: Markdown for the figure's README at every scale: numbers formatted from the runs
    #: (their data and params), protocol and choices stated without hard-coded counts.
    notes: str = ""
    #: Hand-written notes on the paper runs (rendered only at paper scale).
    paper_notes: Optional[PaperNotes] = None
    #: The README's caption; default: the first line of the experiment module's docstring.
    #: Set it when the caption states counts, from the runs' params.
    caption: Optional[str] = None
    #: Other files of the report (e.g. an animated ``learning.gif``), name → content, written
    #: beside figure.png (and logged with it) for the primary reading; names are plain file
    #: names, never the report's own (figure.png, data.csv, claims.csv, README.md).
    files: Dict[str, bytes] = field(default_factory=dict)


# --------------------------------------------------------------------------------------
# Loading runs
# --------------------------------------------------------------------------------------
@dataclass
class Runs:
    """The FINISHED job runs of one figure and profile that are runs of the configs its
    experiment composes today, one row per (arm, seed, reading) (:func:`load_runs`).

    ``frame`` has columns run_id, arm, seed, profile, reading, start_time plus ``params.*`` and the
    last value of every metric (``metrics.*``), as ``mlflow.search_runs`` gives them. If a
    job was forced to run again, only its latest run is kept.
    """

    figure: str
    profile: str
    frame: pd.DataFrame
    _client: object = field(repr=False, default=None)
    #: The FINISHED job runs of the figure and profile not in ``frame`` (other settings,
    #: configs no longer composed, study runs), counted (:mod:`sbrl.report.selection`).
    left_out: "LeftOut" = field(default_factory=lambda: LeftOut())
    #: The study runs of the figure and profile (all of them; :mod:`sbrl.report.studies`
    #: selects each study's own configs).
    studies: pd.DataFrame = field(default_factory=pd.DataFrame, repr=False)
    #: The runs on pilot seeds that are not of a study (the studies' baseline arms, run at
    #: the experiment's own config), all of them.
    pilot: pd.DataFrame = field(default_factory=pd.DataFrame, repr=False)

    def __len__(self) -> int:
        return len(self.frame)

    @property
    def arms(self) -> List[str]:
        return sorted(self.frame["arm"].unique())

    @property
    def readings(self) -> List[str]:
        """The readings these runs ran under, primary first."""
        found = set(self.frame["reading"]) if "reading" in self.frame else set()
        return ([PRIMARY] if PRIMARY in found else []) + sorted(found - {PRIMARY})

    #: The reading these runs were chosen for by :meth:`under` (None: not chosen by reading).
    chosen_reading: Optional[str] = None

    @property
    def reading(self) -> str:
        """The reading of these runs: the one :meth:`under` chose them for (its stand-ins
        included), else the readings they ran under."""
        if self.chosen_reading is not None:
            return self.chosen_reading
        readings = self.readings
        return readings[0] if len(readings) == 1 else "+".join(readings)

    @property
    def label(self) -> str:
        """The profile, and the reading unless primary (``paper, reading rv_calibrated``): for
        a figure's title, which each reading's figure repeats."""
        return self.profile if self.reading == PRIMARY else f"{self.profile}, reading {self.reading}"

    def seeds_below(self, n: Optional[int]) -> "Runs":
        """The runs of seeds 0 .. n − 1 (all if n is None)."""
        if n is None:
            return self
        return dataclasses.replace(self, frame=self.frame[self.frame["seed"] < n].reset_index(drop=True))

    def under(self, reading: str, unchanged: Sequence[str] = ()) -> "Runs":
        """The runs of one reading; for the arms in ``unchanged`` (arms the reading leaves as
        they are: their jobs were skipped) the primary reading's runs stand in."""
        frame = self.frame
        mine = frame[frame["reading"] == reading]
        stand_in = frame[(frame["reading"] == PRIMARY) & frame["arm"].isin(list(unchanged))
                         & ~frame["arm"].isin(set(mine["arm"]))]
        picked = pd.concat([mine, stand_in]).sort_values(["arm", "seed"]).reset_index(drop=True)
        return dataclasses.replace(self, frame=picked, chosen_reading=reading)

    def of_arm(self, arm: str) -> pd.DataFrame:
        return self.frame[self.frame["arm"] == arm]

    def metric_history(self, keys: Sequence[str]) -> pd.DataFrame:
        """Tidy frame (arm, seed, run_id, key, step, value) of the metrics' full histories."""
        rows = []
        for run in self.frame.itertuples(index=False):
            for key in keys:
                history = tracking.with_retry(self._client.get_metric_history, run.run_id, key)
                rows.extend((run.arm, run.seed, run.run_id, key, m.step, m.value) for m in history)
        out = pd.DataFrame(rows, columns=["arm", "seed", "run_id", "key", "step", "value"])
        return out.sort_values(["arm", "seed", "key", "step"]).reset_index(drop=True)

    def npz(self, run_id: str, name: str) -> Dict[str, np.ndarray]:
        """The arrays of a run's ``<name>.npz`` artifact (loaded without pickle)."""
        return tracking.download_npz(run_id, name)

    def param_values(self, key: str, arm: Optional[str] = None) -> List[str]:
        """The distinct logged values of config parameter ``key`` (e.g. ``agent.n_minibatches``)
        over the runs (of ``arm``), sorted; [] if no run logged it."""
        column = f"params.{key}"
        frame = self.frame if arm is None else self.of_arm(arm)
        if column not in frame:
            return []
        values = sorted({str(v) for v in frame[column].dropna()}, key=_natural)
        return [_number_text(v) for v in values]

    def param(self, key: str, arm: Optional[str] = None, default: str = "?") -> str:
        """The value of ``key`` as text for a README (``"200"``; ``"100/200"`` if the runs differ;
        ``default`` if not logged)."""
        values = self.param_values(key, arm)
        return "/".join(values) if values else default

    def commits(self) -> List[str]:
        """The distinct ``sbrl.git_commit`` tags of the runs (full hashes, ``-dirty`` kept)."""
        column = f"tags.{tracking.TAG_GIT}"
        if column not in self.frame:
            return []
        return sorted({str(c) for c in self.frame[column].dropna() if str(c)})

    def provenance(self) -> str:
        """When and at which commit the runs started: ``started 2026-12-15 at commit ac8211a``."""
        parts = []
        if "start_time" in self.frame and self.frame["start_time"].notna().any():
            start = pd.to_datetime(self.frame["start_time"], utc=True)
            first, last = start.min().strftime("%Y-%m-%d"), start.max().strftime("%Y-%m-%d")
            parts.append(f"started {first}" if first == last else f"started {first} to {last}")
        commits = [_short_commit(c) for c in self.commits()]
        if commits:
            parts.append(f"at commit{'s' if len(commits) > 1 else ''} {', '.join(commits)}")
        return " ".join(parts)


def counted(count, noun: str, plural: Optional[str] = None) -> str:
    """``counted("10", "episode")`` → ``"10 episodes"``, ``counted("1", "episode")`` → ``"1 episode"``."""
    return f"{count} {noun if str(count) == '1' else (plural or noun + 's')}"


def _natural(text: str):
    try:
        return (0, float(text), text)
    except ValueError:
        return (1, 0.0, text)


def _number_text(text: str) -> str:
    """'200.0' -> '200' (params are logged as text, integers sometimes as floats)."""
    try:
        value = float(text)
    except ValueError:
        return text
    return str(int(value)) if value.is_integer() and "e" not in text.lower() else text


def _short_commit(commit: str) -> str:
    head, dirty = (commit[:-len("-dirty")], "-dirty") if commit.endswith("-dirty") else (commit, "")
    return head[:7] + dirty


class UnknownFigure(LookupError):
    """A figure id (or experiment name) that no conf/experiment/*.yaml has."""


class NoRuns(LookupError):
    """The figure has no FINISHED job runs of the profile in the store (nothing is rendered);
    ``left_out``: the runs it has of other configs, if any."""

    def __init__(self, figure: str, profile: str, store: str, other_profiles: Dict[str, int],
                 left_out: Optional["LeftOut"] = None):
        self.figure, self.profile, self.store, self.other_profiles = figure, profile, store, other_profiles
        self.left_out = left_out
        why = f" of today's configs ({left_out.text()})" if left_out else ""
        super().__init__(f"{figure}: no FINISHED {profile} runs{why} in {store}")


class IncompleteRuns(NoRuns):
    """The primary reading lacks some of the text's runs (an arm with fewer seeds than the
    profile's ``runs``, or none): rendering it would overwrite a report with a partial one.
    ``render(..., allow_incomplete=True)`` (``--allow-incomplete``) renders it anyway."""

    def __init__(self, figure: str, profile: str, store: str, short: Dict[str, str]):
        super().__init__(figure, profile, store, {})
        self.short = short
        LookupError.__init__(self, f"{figure}: the primary reading's {profile} runs in {store} are incomplete "
                                   f"(runs per arm: {', '.join(f'{a} {t}' for a, t in short.items())})")


class OutDirRefused(ValueError):
    """A smoke render aimed at ``reports/`` or at a directory holding paper-scale reports."""


def load_runs(figure: str, profile: str = "paper", studies_only: bool = False) -> Runs:
    """The figure's FINISHED job runs of ``profile`` (``paper`` or ``smoke``; never the one
    for the other) that are runs of the configs its experiment composes today: for each
    (arm, reading, seed) in the store, the run whose config hash is that of today's config
    (:mod:`sbrl.report.selection`); the others are counted in :attr:`Runs.left_out`, study
    runs kept apart in :attr:`Runs.studies`. Raises :class:`NoRuns` (a LookupError) if no
    run is left (``studies_only``: if there are neither study runs nor runs on pilot seeds;
    the frame of verdict runs may then be empty: a study is read before the paper seeds run)."""
    import importlib

    import mlflow

    if profile not in PROFILES:
        raise ValueError(f"unknown profile {profile!r} (known: {', '.join(PROFILES)})")
    store = tracking.tracking_uri()
    client = tracking.client()
    exp = tracking.with_retry(client.get_experiment_by_name, figure)
    if exp is None:
        raise NoRuns(figure, profile, store, {})
    mlflow.set_tracking_uri(store)
    frame = tracking.with_retry(
        mlflow.search_runs,
        experiment_ids=[exp.experiment_id],
        filter_string=f"attributes.status = 'FINISHED' and tags.`{tracking.TAG_KIND}` = 'job'",
        max_results=50000,
    )
    if frame.empty:
        raise NoRuns(figure, profile, store, {})
    frame = frame.rename(columns={
        f"tags.{tracking.TAG_ARM}": "arm",
        f"tags.{tracking.TAG_SEED}": "seed",
        f"tags.{tracking.TAG_PROFILE}": "profile",
        f"tags.{tracking.TAG_READING}": "reading",
    })
    # runs from before readings existed carry no reading tag: their configs are not those
    # of any reading now, so they are not rendered (re-run the figure)
    frame = frame[frame["reading"].notna()] if "reading" in frame else frame.iloc[0:0]
    if frame.empty:
        raise NoRuns(figure, profile, store, {})
    frame["seed"] = frame["seed"].astype(int)
    counts = frame["profile"].value_counts().to_dict()
    frame = frame[frame["profile"] == profile]
    if frame.empty:
        raise NoRuns(figure, profile, store, {str(k): int(v) for k, v in counts.items()})
    # exactly the runs of the configs the figure's experiment composes today (selection.py);
    # study runs and runs on pilot seeds are kept apart for the Studies section
    study_column = f"tags.{tracking.TAG_STUDY}"
    in_study = (frame[study_column].fillna("") != "") if study_column in frame else pd.Series(False, frame.index)
    on_pilot = ~in_study & (frame["seed"] >= PILOT_SEEDS_FROM)
    studies, pilot = frame[in_study].reset_index(drop=True), frame[on_pilot].reset_index(drop=True)
    left_out = LeftOut(study=len(studies), pilot=len(pilot))
    specs = _experiment_specs()
    if figure not in specs:
        raise NoRuns(figure, profile, store, {})
    experiment, spec = specs[figure]
    module = importlib.import_module(str(spec["module"]))
    expected = Expected(experiment, profile, arm_option=getattr(module, "arm_option", None))
    frame = frame[~in_study & ~on_pilot]
    kept = select(frame, expected, left_out)
    if (studies.empty and pilot.empty) if studies_only else kept.empty:
        raise NoRuns(figure, profile, store, {}, left_out)
    return Runs(figure=figure, profile=profile, frame=kept, _client=client, left_out=left_out, studies=studies,
                pilot=pilot)


# --------------------------------------------------------------------------------------
# Statistics the figures share
# --------------------------------------------------------------------------------------
def bootstrap_band(values: np.ndarray, level: float = 0.95, n_boot: int = 2000, seed: int = 0):
    """Mean over runs (axis 0) and its percentile-bootstrap confidence band at ``level``."""
    values = np.asarray(values, dtype=float)
    mean = values.mean(axis=0)
    if values.shape[0] < 2:
        return mean, mean.copy(), mean.copy()
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, values.shape[0], size=(n_boot, values.shape[0]))
    boots = values[idx].mean(axis=1)
    lo, hi = np.percentile(boots, [50 * (1 - level), 50 * (1 + level)], axis=0)
    return mean, lo, hi


def curves_by_arm(history: pd.DataFrame, key: str) -> Dict[str, tuple]:
    """For each arm, (steps, runs × steps values) of one metric; runs cut to common length."""
    out = {}
    for arm, frame in history[history["key"] == key].groupby("arm"):
        series = [g.sort_values("step") for _, g in frame.groupby("seed")]
        n = min(len(s) for s in series)
        steps = series[0]["step"].to_numpy()[:n]
        out[arm] = (steps, np.stack([s["value"].to_numpy()[:n] for s in series]))
    return out


def plot_band(ax, steps, values, label: str, color=None, level: float = 0.95) -> None:
    """Mean line with its bootstrap band."""
    mean, lo, hi = bootstrap_band(values, level=level)
    (line,) = ax.plot(steps, mean, label=label, color=color)
    ax.fill_between(steps, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)


# --------------------------------------------------------------------------------------
# Rendering
# --------------------------------------------------------------------------------------
def _experiment_specs() -> Dict[str, Tuple[str, dict]]:
    """figure id → (experiment name, its conf/experiment/<name>.yaml as plain data)."""
    import yaml

    out = {}
    for path in sorted((REPO_ROOT / "conf" / "experiment").glob("*.yaml")):
        data = yaml.safe_load(path.read_text()) or {}
        if data.get("figure") and data.get("module"):
            out[str(data["figure"])] = (path.stem, data)
    return out


def figure_id(name: str) -> str:
    """The figure ``name`` names: a figure id (``fig-3.1``) or its experiment's name
    (``fig_3_1``, as ``python -m sbrl experiment=`` takes it). Raises :class:`UnknownFigure`
    for any other name."""
    specs = _experiment_specs()
    by_experiment = {experiment: figure for figure, (experiment, _) in specs.items()}
    figure = by_experiment.get(name, name)
    if figure not in specs:
        raise UnknownFigure(f"unknown figure {name!r} (known: {', '.join(specs)}, or their experiments' names "
                            f"as python -m sbrl takes them, e.g. {next(iter(by_experiment), '')})")
    return figure


def experiment_modules() -> Dict[str, str]:
    """figure id → experiment module, read from conf/experiment/*.yaml."""
    return {figure: str(data["module"]) for figure, (_, data) in _experiment_specs().items()}


def claim_row(claim: Claim, limits: Dict[str, "Threshold"]) -> dict:
    """A claim's row of claims.csv: its verdict from its evidence and threshold (module
    sbrl.report.verdicts), or undecided."""
    row = {"claim_id": claim.claim_id, "dissertation": claim.dissertation, "measured": claim.measured,
           "note": claim.note, "statistic": "", "value": np.nan, "ci_low": np.nan, "ci_high": np.nan,
           "threshold": "", "verdict": "undecided", "seeds_needed": np.nan, "holds": None}
    if claim.evidence is None:
        if claim.holds is not None:
            raise ValueError(f"{claim.claim_id}: a verdict needs its evidence (a statistic over the runs)")
        return row
    if claim.claim_id not in limits:
        raise LookupError(f"{claim.claim_id} has no threshold in CATALOGUE.md's claim tables")
    decision = decide(claim.evidence, limits[claim.claim_id])
    row.update(statistic=claim.evidence.statistic, value=decision.value, ci_low=decision.ci_low,
               ci_high=decision.ci_high, threshold=str(limits[claim.claim_id]), verdict=decision.verdict,
               seeds_needed=np.nan if decision.seeds_needed is None else decision.seeds_needed,
               holds={"holds": True, "fails": False}.get(decision.verdict))
    return row


def claims_frame(claims: Iterable[Claim], scale: str, runs: int, reading: str = PRIMARY) -> pd.DataFrame:
    limits = thresholds()
    from sbrl.report.studies import calibrated_note

    rows = [dict(claim_row(c, limits), scale=scale, runs=runs, reading=reading, primary=reading == PRIMARY,
                 extra_seeds=False) for c in claims]
    for row in rows:
        row["note"] = calibrated_note(row["claim_id"], reading, row["note"])
    return pd.DataFrame(rows, columns=CLAIM_COLUMNS)


def experiment_of(figure: str) -> str:
    """The experiment (conf/experiment/<name>.yaml) whose ``figure`` is ``figure``."""
    specs = _experiment_specs()
    if figure not in specs:
        raise LookupError(f"unknown figure {figure!r}")
    return specs[figure][0]


@dataclass
class ReadingRender:
    """One reading's part of a report: its runs, what its report returned, its claims."""

    reading: str
    runs: Runs
    rendered: Rendered
    claims: pd.DataFrame
    unchanged: List[str]  # arms the reading leaves as in the primary reading


def _cell(text) -> str:
    """A markdown table cell: a literal '|' (as in |x|) must not end the cell."""
    return str(text).replace("|", "\\|")


def _holds_text(value) -> str:
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return "undecided"
    return "holds" if bool(value) else "fails"


def output_dir(profile: str, out_dir: Union[str, Path, None] = None) -> Path:
    """Where a report of ``profile`` goes: ``out_dir`` if given, else ``reports/`` (paper) or
    ``outputs/smoke-reports/`` (smoke). Raises :class:`OutDirRefused` for a smoke report aimed
    at ``reports/`` or at a directory that holds a paper-scale report."""
    if profile not in PROFILES:
        raise ValueError(f"unknown profile {profile!r} (known: {', '.join(PROFILES)})")
    if out_dir is None:
        return REPORTS_DIR if profile == "paper" else SMOKE_REPORTS_DIR
    out_dir = Path(out_dir)
    if profile != "paper":
        if _same_dir(out_dir, REPORTS_DIR):
            raise OutDirRefused(f"--profile {profile} cannot write into {_shown(REPORTS_DIR)}/: it holds the "
                                f"paper-scale reports only; {profile} reports go to {_shown(SMOKE_REPORTS_DIR)}/ "
                                "(the default) or another --out")
        held = paper_reports_in(out_dir)
        if held:
            raise OutDirRefused(f"--profile {profile} cannot write into {_shown(out_dir)}/: it holds paper-scale "
                                f"reports ({', '.join(held)}); {profile} reports go to {_shown(SMOKE_REPORTS_DIR)}/ "
                                "(the default) or another --out")
    return out_dir


def paper_reports_in(out_dir: Path) -> List[str]:
    """The figures of ``out_dir`` whose report (claims.csv) is at paper scale."""
    held = []
    for path in sorted(Path(out_dir).glob("*/claims.csv")):
        try:
            scales = set(pd.read_csv(path, usecols=["scale"])["scale"].dropna().astype(str))
        except (ValueError, pd.errors.EmptyDataError):
            continue
        if "paper" in scales:
            held.append(path.parent.name)
    return held


def _same_dir(a: Path, b: Path) -> bool:
    return Path(a).resolve() == Path(b).resolve()


def _shown(path: Path) -> str:
    """A path as a reader types it: relative to the working directory or the repo if inside."""
    path = Path(path).resolve()
    for base in (Path.cwd().resolve(), REPO_ROOT):
        try:
            return str(path.relative_to(base)) or "."
        except ValueError:
            continue
    return str(path)


def not_rendered_message(err: NoRuns, out_dir: Union[str, Path, None] = None) -> str:
    """The one line saying that a figure was not rendered and what became of its report:
    ``fig-4.3: no FINISHED paper runs in <store>; reports/fig-4.3 left as committed (...)``."""
    if out_dir is None:
        out_dir = REPORTS_DIR if err.profile == "paper" else SMOKE_REPORTS_DIR
    target = Path(out_dir) / err.figure
    if not target.exists():
        kept = "not written"
    elif _same_dir(out_dir, REPORTS_DIR):
        kept = "left as committed"
    else:
        kept = "left unchanged"
    if err.profile == "paper" and err.other_profiles.get("smoke"):
        hint = f"render its smoke runs with --profile smoke, into {_shown(SMOKE_REPORTS_DIR)}/"
    else:
        hint = f"run its sweep first: make reproduce-{err.figure}" + (
            "" if err.profile == "paper" else f" PROFILE={err.profile}")
    return f"{err}; {_shown(target)} {kept} ({hint})"


def rerender_command(figure: str, profile: str, out_dir: Path, allow_incomplete: bool = False) -> str:
    """The command that regenerates this report (``python -m sbrl.report fig-4.3``)."""
    words = ["python", "-m", "sbrl.report", figure]
    if profile != "paper":
        words += ["--profile", profile]
    if allow_incomplete:
        words += ["--allow-incomplete"]
    if not _same_dir(out_dir, output_dir(profile, None)):
        words += ["--out", _repo_path(out_dir)]
    return " ".join(shlex.quote(w) for w in words)


def render(figure: str, profile: str = "paper", out_dir: Union[str, Path, None] = None,
           log_to_mlflow: bool = True, allow_incomplete: bool = False) -> Path:
    """Render one figure's report from its FINISHED ``profile`` runs; returns its directory.

    ``out_dir`` defaults to ``reports/`` (paper) or ``outputs/smoke-reports/`` (smoke).
    ``figure``: its id or its experiment's name (:func:`figure_id`; :class:`UnknownFigure`).
    Raises :class:`NoRuns` (nothing written: a committed report stays as it is) when the
    figure has no such runs, :class:`IncompleteRuns` (a NoRuns) when an arm of its sweep has
    fewer primary-reading runs than the text's (unless ``allow_incomplete``: the report then
    says which are missing), :class:`OutDirRefused` for a smoke report aimed at paper reports.
    """
    import importlib

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = output_dir(profile, out_dir)
    specs = _experiment_specs()
    figure = figure_id(figure)
    experiment, spec = specs[figure]
    module = importlib.import_module(str(spec["module"]))
    every = load_runs(figure, profile)
    # the text's number of runs per arm (seeds 0 .. n − 1) at this profile; None if unsaid
    n_text = (spec.get("scales") or {}).get(profile, {}).get("runs")
    parts, extra, incomplete = [], [], []
    primary_seeds = every.under(PRIMARY).seeds_below(n_text).frame.groupby("arm")["seed"].nunique()
    if n_text is not None:
        # an experiment whose arm names carry a swept value (fig-6.5: ``random_g0.1``) lists
        # its arms itself (``sweep_arms(spec, profile)``)
        arms = module.sweep_arms(spec, profile) if hasattr(module, "sweep_arms") else sweep_arms(spec)
        short = {arm: f"{primary_seeds.get(arm, 0)} of {n_text}" for arm in arms
                 if primary_seeds.get(arm, 0) < int(n_text)}
        if short and not allow_incomplete:
            raise IncompleteRuns(figure, profile, tracking.tracking_uri(), short)
        if short:
            incomplete.append((PRIMARY, short))
    from sbrl.app import readings_of

    own_readings = readings_of(experiment)
    for reading in _rendered_readings(experiment, every, module):
        if reading in own_readings or reading in every.readings:
            unchanged = _unchanged_arms(experiment, every, reading, getattr(module, "arm_option", None))
        else:  # a reading of the figure this one reads (module.readings_read): its own runs stand as they are
            unchanged = every.arms
        runs_all = every.under(reading, unchanged)
        own = ~runs_all.frame["arm"].isin(unchanged)
        if reading != PRIMARY and unchanged and own.any():
            # the primary runs stand in on the seeds this reading ran, not on the primary's
            # extra seeds: its arms and theirs are compared seed for seed
            seeds = set(runs_all.frame.loc[own, "seed"])
            runs_all = dataclasses.replace(runs_all, frame=runs_all.frame[own | runs_all.frame["seed"].isin(seeds)]
                                           .reset_index(drop=True))
        # the verdicts on the text's number of seeds; seeds beyond them (run to decide an
        # inconclusive claim) give extra rows, labelled (claims.csv column extra_seeds)
        runs = runs_all.seeds_below(n_text)
        have = runs.frame.groupby("arm")["seed"].nunique()
        short = {arm: f"{have.get(arm, 0)} of {n}" for arm, n in primary_seeds.items() if have.get(arm, 0) < n}
        if reading != PRIMARY and short:
            # a reading whose sweep has not finished: judged on fewer seeds it would mislead
            log.info("%s: reading %s not rendered, its runs are incomplete (%s)", figure, reading,
                     ", ".join(f"{a} {t}" for a, t in short.items()))
            incomplete.append((reading, short))
            continue
        rendered: Rendered = module.report(runs)
        missing = set(module.CLAIMS) - {c.claim_id for c in rendered.claims}
        if missing:
            raise AssertionError(f"{figure} report did not evaluate claims {sorted(missing)}")
        parts.append(ReadingRender(reading, runs, rendered, claims_frame(rendered.claims, profile, len(runs), reading),
                                   unchanged))
        if len(runs_all) > len(runs):
            more = module.report(runs_all)
            plt.close(more.figure)  # the extra rows have no figure of their own
            extra.append(claims_frame(more.claims, profile, len(runs_all), reading).assign(extra_seeds=True))
    if not parts or parts[0].reading != PRIMARY:
        raise NoRuns(figure, f"{profile} primary-reading", tracking.tracking_uri(), {})
    if every.left_out:
        log.info("%s: %s", figure, every.left_out.text())
    from sbrl.report.studies import SENSITIVITY_COLUMNS, render_study, studies_of

    limits = thresholds()
    studies = [render_study(study, every, module, limits) for study in studies_of(experiment)]
    _end_notes_with_studies(parts[0].claims, studies, next((p for p in parts if p.reading == "pilot_tuned"), None))

    files = report_files(parts[0].rendered)  # checked before anything is written
    target = Path(out_dir) / figure
    target.mkdir(parents=True, exist_ok=True)
    for old in [*target.glob("figure-*.png"), *target.glob("study-*.png"), *target.glob("sensitivity.csv")]:
        old.unlink()  # a reading or study rendered before and not now
    for study in studies:
        if study.figure is not None:
            study.figure.savefig(target / f"study-{study.study.name}.png", dpi=120, bbox_inches="tight")
            plt.close(study.figure)
    rows = [st.rows[SENSITIVITY_COLUMNS] for st in studies if not st.rows.empty]
    if rows:
        pd.concat(rows, ignore_index=True).to_csv(target / "sensitivity.csv", index=False)
    for part in parts:
        name = "figure.png" if part.reading == PRIMARY else f"figure-{part.reading}.png"
        part.rendered.figure.savefig(target / name, dpi=120, bbox_inches="tight")
        plt.close(part.rendered.figure)
    for name, content in files.items():
        (target / name).write_bytes(content)
    pd.concat([p.rendered.data.assign(reading=p.reading) for p in parts]).to_csv(target / "data.csv", index=False)
    claims = pd.concat([p.claims for p in parts] + extra, ignore_index=True)
    claims.to_csv(target / "claims.csv", index=False)
    (target / "README.md").write_text(_figure_readme(figure, module, parts, claims, target, incomplete,
                                                     every.left_out, studies))
    write_index(out_dir, scale=runs.profile)
    if log_to_mlflow:
        _log_report_run(figure, target, every)
    log.info("rendered %s (%s, %d runs, readings %s) to %s", figure, every.profile, len(every),
             ", ".join(p.reading for p in parts), target)
    return target


REPORT_FILES = ("figure.png", "data.csv", "claims.csv", "README.md")


def _end_notes_with_studies(claims: pd.DataFrame, studies: Sequence, tuned: Optional[ReadingRender] = None) -> None:
    """Each failing or inconclusive primary claim a study informs: its note ends with the
    study's computed sentence (:func:`sbrl.report.studies.study_sentence`), in place, with
    the claim's verdict on the paper seeds under ``pilot_tuned`` where that reading was
    rendered (``tuned``)."""
    from sbrl.report.studies import study_sentence

    confirmed = {} if tuned is None else {r["claim_id"]: r for _, r in tuned.claims.iterrows()}
    for i, row in claims.iterrows():
        if row["verdict"] == "holds":
            continue
        sentences = [study_sentence(st, row["claim_id"], confirmed.get(row["claim_id"]),
                                    None if tuned is None else tuned.runs) for st in studies]
        sentences = [x for x in sentences if x]
        if sentences:
            note = row["note"].strip() if isinstance(row["note"], str) else ""
            if note and not note.endswith((".", "!", "?")):
                note += "."  # the note's last sentence ends before the study's begins
            claims.at[i, "note"] = " ".join([note, *sentences] if note else sentences)


def report_files(rendered: Rendered) -> Dict[str, bytes]:
    """The extra files of a report (:attr:`Rendered.files`), checked: plain file names that do
    not replace the report's own files."""
    files = dict(getattr(rendered, "files", None) or {})
    for name, content in files.items():
        if (not name or Path(name).name != name or name in (".", "..") or name in REPORT_FILES
                or name.startswith("figure-")):
            raise ValueError(f"report file name {name!r}: a plain file name other than {', '.join(REPORT_FILES)}")
        if not isinstance(content, (bytes, bytearray)):
            raise TypeError(f"report file {name!r}: content must be bytes (got {type(content).__name__})")
    return files


def sweep_arms(spec: dict) -> List[str]:
    """The arm names an experiment's sweep runs (``hydra.sweeper.params.arm``: a comma list of
    ``<experiment>/<arm>``; a sweep without one runs the defaults list's arm)."""
    listed = ((spec.get("hydra") or {}).get("sweeper") or {}).get("params", {}).get("arm")
    if listed is None:
        return []
    return [a.strip().rsplit("/", 1)[-1] for a in str(listed).split(",") if a.strip()]


def _rendered_readings(experiment: str, runs: Runs, module=None) -> List[str]:
    """The readings to render: the experiment's own (its sweep's), primary first, that have
    runs; then any other reading found in the store; then the readings a report finds in the
    runs of another figure it reads (``module.readings_read(profile)``: table-4.1 compares
    its SVR runs with fig-4.3's RVM-RL under each of fig-4.3's readings)."""
    from sbrl.app import readings_of

    declared = readings_of(experiment)
    found = runs.readings
    out = [r for r in declared if r in found] + [r for r in found if r not in declared]
    read = getattr(module, "readings_read", None)
    return out + ([r for r in read(runs.profile) if r not in out] if read and PRIMARY in out else [])


def _unchanged_arms(experiment: str, runs: Runs, reading: str, arm_option=None) -> List[str]:
    """The arms of these runs that ``reading`` leaves as in the primary reading (their jobs
    were skipped; the primary runs stand in for them). ``arm_option`` maps an arm's name to
    its ``conf/arm/<experiment>/`` option where they differ (fig-6.5's ``random_g0.1``)."""
    if reading == PRIMARY:
        return []
    expected = Expected(experiment, runs.profile, arm_option=arm_option)
    unchanged = []
    for arm in runs.arms:
        cfg = expected.config(arm, reading, 0)  # composed once per process (selection._composed)
        if cfg is not None and not cfg.reading_changed:  # None: an arm that no longer exists
            unchanged.append(arm)
    return unchanged


def _catalogue_link(directory: Path) -> str:
    """The link to CATALOGUE.md (in the repo root, beside reports/) from a README in
    ``directory``: relative inside the repo (``../CATALOGUE.md`` from reports/README.md,
    ``../../CATALOGUE.md`` from a figure's), the file's path from a directory outside it."""
    directory = Path(directory).resolve()
    for root in (Path(REPORTS_DIR).resolve().parent, REPO_ROOT):
        try:
            directory.relative_to(root)
        except ValueError:
            continue
        return Path(os.path.relpath(root / CATALOGUE.name, directory)).as_posix()
    return CATALOGUE.as_posix()


def _repo_path(path: Path) -> str:
    """A path as written in a README: relative to the repo root if inside it, else absolute."""
    path = Path(path).resolve()
    try:
        return path.relative_to(REPO_ROOT).as_posix() or "."
    except ValueError:
        return path.as_posix()


def interval_text(row) -> str:
    """``-12.3 [-40.1, 10.2] vs > 0`` (value, its 95% interval, the threshold); "" if none."""
    value = getattr(row, "value", np.nan)
    if value is None or pd.isna(value):
        return ""
    return f"{_num(value)} [{_num(row.ci_low)}, {_num(row.ci_high)}] vs {row.threshold}"


def _num(x: float) -> str:
    x = float(x)
    return f"{x:.3g}" if abs(x) < 1e4 else f"{x:.2e}"


def verdict_text(row) -> str:
    """The verdict of a claims.csv row (claims.csv files from before intervals: from ``holds``)."""
    verdict = getattr(row, "verdict", None)
    if isinstance(verdict, str) and verdict:
        needed = getattr(row, "seeds_needed", np.nan)
        if verdict == "inconclusive" and not pd.isna(needed):
            if float(needed) > SEEDS_BOUND:  # the estimate sits within the noise of its threshold
                return f"inconclusive (more seeds would not decide it: over {SEEDS_BOUND} per arm)"
            return f"inconclusive (~{int(needed)} seeds per arm would decide it)"
        return verdict
    return _holds_text(None if pd.isna(row.holds) else row.holds)


def _claims_table(claims: pd.DataFrame, extra: Optional[pd.DataFrame] = None) -> List[str]:
    """The claims as a table; with ``extra`` (the same reading's extra-seeds rows) a last column
    gives each re-run claim's verdict on the extra seeds beside the one on the text's seeds."""
    if claims.empty:
        return ["This figure has no measured claim: the text states none that its runs can check, so the report "
                "shows the data only."]
    more = {} if extra is None else {r.claim_id: r for r in extra.itertuples(index=False)}
    head = "| claim | dissertation | measured | statistic: value [95% CI] vs threshold | verdict |"
    lines = [head + (" with extra seeds |" if more else ""), "|---|---|---|---|---|" + ("---|" if more else "")]
    for row in claims.itertuples(index=False):
        statistic = f"{_cell(row.statistic)}: {interval_text(row)}" if interval_text(row) else ""
        line = (f"| {row.claim_id} | {_cell(row.dissertation)} | {_cell(row.measured)} | {statistic} | "
                f"{verdict_text(row)} |")
        if more:
            e = more.get(row.claim_id)
            line += (f" **{verdict_text(e)}**: {interval_text(e)} ({int(e.runs)} runs) |" if e is not None
                     else " — |")
        lines.append(line)
    return lines


def _claim_notes(claims: pd.DataFrame) -> List[str]:
    notes = [(r.claim_id, r.note) for r in claims.itertuples(index=False) if isinstance(r.note, str) and r.note]
    return [f"- **{cid}**: {note}" for cid, note in notes]


def _figure_readme(figure: str, module, parts: List[ReadingRender], claims: pd.DataFrame, target: Path,
                   incomplete: Sequence[Tuple[str, Dict[str, str]]] = (), left_out: Optional[LeftOut] = None,
                   studies: Sequence = ()) -> str:
    from sbrl.app import reading_text
    from sbrl.report.studies import studies_markdown

    primary = parts[0]
    runs, rendered = primary.runs, primary.rendered
    if rendered.caption:
        caption = rendered.caption.strip()
    else:
        caption = (module.__doc__ or "").strip().splitlines()[0] if module.__doc__ else figure
    provenance = runs.provenance()
    scale = f"Scale: **{runs.profile}**, {len(runs)} runs ({', '.join(runs.arms)})"
    scale += f", {provenance}." if provenance else "."
    if runs.profile != "paper":
        scale += (f" A {runs.profile} report: tiny counts, the same code path; its verdicts test the harness, "
                  "not the dissertation (the paper-scale reports are in reports/).")
    others = parts[1:]
    lines = [f"# {figure} — {caption}", "", "![figure](figure.png)", "", scale, ""]
    if left_out:
        lines += [f"Runs of this figure in the store that are not of today's configs, {left_out.text()} (a report "
                  "renders exactly the runs of the configs its experiment composes).", ""]
    for reading, short in incomplete:
        if reading == PRIMARY:  # rendered with allow_incomplete
            lines += [f"**Incomplete**: the primary reading lacks runs of the text's count (runs per arm: "
                      f"{', '.join(f'{a} {t}' for a, t in short.items())}); these verdicts are provisional "
                      f"until `make reproduce-{figure}` has finished.", ""]
    if others:
        lines += ["Verdicts under the **primary reading** of the text (`reading=primary`: every ambiguous sentence "
                  "read as argued from the text, conf/reading/); the other readings are below.", ""]
    extra = claims[claims.extra_seeds.astype(bool)]
    lines += _claims_table(primary.claims, extra[extra.reading == PRIMARY])
    notes = _claim_notes(primary.claims)
    if notes:
        lines += ["", "## Notes on the claims", ""] + notes
    if rendered.notes:
        lines += ["", rendered.notes.strip()]
    if others:
        names = [p.reading for p in parts]
        lines += ["", "## Readings side by side", "",
                  "Each ambiguous sentence the claims hang on is run under the primary reading and under each "
                  "alternative (one sentence changed at a time; conf/reading/<name>.yaml quotes it)."]
        if len(primary.claims):
            lines += ["", "| claim | " + " | ".join(f"`{n}`" for n in names) + " |", "|---|" + "---|" * len(names)]
        else:  # a figure without a measured claim: its readings' data, no table of verdicts
            lines[-1] += " This figure has no measured claim: each reading's data follows."
        verdicts = {(r.claim_id, r.reading): f"{verdict_text(r).split(' (')[0]}" +
                    (f" ({_num(r.value)} [{_num(r.ci_low)}, {_num(r.ci_high)}])" if interval_text(r) else "")
                    for r in claims[~claims.extra_seeds.astype(bool)].itertuples(index=False)}
        for claim_id in primary.claims["claim_id"]:
            lines.append(f"| {claim_id} | " + " | ".join(verdicts.get((claim_id, n), "—") for n in names) + " |")
        for part in others:
            kept = (f" Arms it leaves as they are (their primary runs stand in): {', '.join(part.unchanged)}."
                    if part.unchanged else "")
            lines += ["", f"### Reading `{part.reading}`", "", reading_text(part.reading), "",
                      f"{len(part.runs)} runs ({', '.join(part.runs.arms)}).{kept}", "",
                      f"![{part.reading}](figure-{part.reading}.png)", ""]
            lines += _claims_table(part.claims)
            notes = _claim_notes(part.claims)
            if notes:
                lines += [""] + notes
            if part.rendered.notes:
                lines += ["", part.rendered.notes.strip().replace("## These runs", "These runs:")]
    not_yet = [(reading, short) for reading, short in incomplete if reading != PRIMARY]
    if not_yet:
        lines += ["", "## Readings not rendered yet", ""]
        lines += [f"- `{reading}`: its sweep has not finished (runs per arm: "
                  f"{', '.join(f'{a} {t}' for a, t in short.items())}); `make reproduce-{figure}` resumes it."
                  for reading, short in not_yet]
    extra = claims[claims.extra_seeds.astype(bool)]
    if not extra.empty:
        lines += ["", "## With extra seeds", "",
                  f"Claims the text's {len(runs.frame.seed.unique())} seeds left inconclusive, decided again on more "
                  "seeds of the same configs (seeds beyond the text's; `python -m sbrl -m experiment=... "
                  "reading=... seed=range(a,b)` adds them). The verdicts above stay those of the text's seeds.", ""]
        for reading, rows in extra.groupby("reading", sort=False):
            lines += [f"Reading `{reading}`, {int(rows.runs.iloc[0])} runs:", ""] + _claims_table(rows) + [""]
    lines += studies_markdown(studies)
    if rendered.paper_notes is not None and runs.profile == "paper":
        lines += ["", "## Notes on the paper runs", "", _paper_notes_origin(rendered.paper_notes, runs), "",
                  rendered.paper_notes.text.strip()]
    partial = any(reading == PRIMARY for reading, _ in incomplete)  # rendered with allow_incomplete
    lines += ["", "Data: [data.csv](data.csv) (what the figures plot, by reading), [claims.csv](claims.csv). "
              f"Claim definitions: [CATALOGUE.md]({_catalogue_link(target)}).",
              f"Re-render: `{rerender_command(figure, runs.profile, target.parent, partial)}`.", ""]
    return "\n".join(lines)


def _paper_notes_origin(notes: PaperNotes, runs: Runs) -> str:
    """The line above hand-written notes: which runs they describe, and whether those are the
    runs rendered above."""
    rendered = f"{len(runs)} {runs.profile} runs" + (f", {runs.provenance()}" if runs.provenance() else "")
    commits = runs.commits()
    quote = " A dated quote: its numbers were typed from those runs, not computed when this report was rendered."
    if notes.commits and commits and all(any(c.startswith(n) for n in notes.commits) for c in commits):
        return f"*Written by hand for the runs rendered above: {notes.runs}.{quote}*"
    if notes.commits and commits:
        return (f"*Written by hand for {notes.runs}.{quote} The runs rendered above are others ({rendered}): "
                "where a number below differs from the data above, the data are current and these notes "
                "are out of date.*")
    return (f"*Written by hand for {notes.runs}; their numbers are those runs'.{quote} Rendered above: {rendered} "
            "(where a number below differs from the data above, the data are current).*")


def write_index(out_dir: Union[str, Path, None] = None, scale: Optional[str] = None) -> Path:
    """``<out_dir>/README.md`` (default ``reports/README.md``) and ``<out_dir>/overview.png``,
    from the claims.csv of every figure rendered there, at one scale; the runs are not needed
    (``python -m sbrl.report --index``).

    The README opens with one row per figure in the dissertation's order (its claims, their
    verdicts under the primary reading, on extra seeds where run, and why:
    :mod:`sbrl.report.overview`), then the forest plot of every claim, then every claim under
    every reading. ``scale`` defaults to ``paper`` for ``reports/`` or a directory holding a
    paper report, else ``smoke``; rows of another scale (a stray smoke claims.csv) are left out.
    """
    from sbrl.report import overview

    out_dir = Path(REPORTS_DIR if out_dir is None else out_dir)
    if scale is None:
        scale = "paper" if _same_dir(out_dir, REPORTS_DIR) or paper_reports_in(out_dir) else "smoke"
    if scale != "paper" and _same_dir(out_dir, REPORTS_DIR):
        raise OutDirRefused(f"{_shown(REPORTS_DIR)}/README.md lists paper-scale reports only")
    key = overview.figure_sort_key(overview.dissertation_order())
    frames: Dict[str, pd.DataFrame] = {}
    for path in sorted(out_dir.glob("*/claims.csv"), key=lambda p: key(p.parent.name)):
        raw = pd.read_csv(path)
        frame = raw[raw["scale"].astype(str) == scale]
        # a report of another scale is left out; one without claims has no scale column to tell,
        # its README does
        if (raw.empty and scale not in _scales_of(path.parent)) or (not raw.empty and frame.empty):
            continue
        if "reading" not in frame:  # a claims.csv from before readings existed
            frame = frame.assign(reading=PRIMARY, primary=True)
        frames[path.parent.name] = frame
    catalogue = f"[CATALOGUE.md]({_catalogue_link(out_dir)})"
    if scale == "paper":
        lines = ["# Reproduction reports", "",
                 "Every claim of every figure rendered so far, checked against our paper-scale runs (claim ids "
                 f"C-<figure>-<name>; the figures, their parameters and each claim's definition are in {catalogue}). "
                 "Each figure's folder has its figure, the data it plots and notes on the claims. Regenerate with "
                 "`make report`: a figure is re-rendered from its paper-scale runs only, and one without any keeps "
                 "its report as committed; this page and overview.png are computed from the figures' claims.csv "
                 "(`python -m sbrl.report --index`).", ""]
    else:
        lines = [f"# Reproduction reports at {scale} scale", "",
                 f"Every claim of every figure rendered here from {scale} runs (tiny counts, the same code path): "
                 "these verdicts test the harness, not the dissertation; the paper-scale reports are in reports/. "
                 f"Claim ids C-<figure>-<name>, defined in {catalogue}. "
                 f"Regenerate with `make report PROFILE={scale}`.", ""]
    lines += ["## By figure", "",
              "A claim **holds** when the whole 95% interval of its statistic lies on the claim's side of its "
              "threshold, **fails** when it lies on the other side, and is **inconclusive** when it straddles it. "
              "Counts are under the primary reading of the text, on the text's seeds; \"with extra seeds\": the "
              "claims re-run on more seeds. \"why\": the worst failing claim, else the inconclusive one nearest to "
              "a verdict, else the holding one nearest to its threshold (extra seeds where run).", ""]
    lines += overview.summary_lines(frames)
    picture = overview.write_overview(frames, out_dir / "overview.png", scale)
    if picture is not None:
        lines += ["", "![every claim](overview.png)", "",
                  "Each row is one claim under the primary reading: its statistic (dot) and 95% interval (bar) as the "
                  "margin to its threshold divided by the claim's scale (the largest of |threshold| and the "
                  "interval's ends), so that 0 is the threshold and the right side is the claim's; the thin bar "
                  "below a row is the same claim on extra seeds."]
    alone = sorted(out_dir.glob("studies/*/README.md"))
    if alone:  # studies rendered from their pilot runs before their figure's report (studies.render_alone)
        lines += ["", "## Studies rendered on their own", "",
                  "Sweeps of settings the text leaves open, on pilot seeds (100 and up), rendered from their runs "
                  "alone (`python -m sbrl.report.studies NAME`); they never change a verdict above.", ""]
        lines += [f"- [{path.parent.name}]({path.relative_to(out_dir).as_posix()})" for path in alone]
    lines += ["", "## Every claim", "",
              "Each claim is checked under the primary reading of the text (bold) and under every "
              "alternative reading its figure runs (`reading` column; conf/reading/ quotes the sentence).", "",
              "| figure | claim | reading | dissertation | measured | value [95% CI] vs threshold | verdict | scale | "
              "runs |", "|---|---|---|---|---|---|---|---|---|"]
    for figure, frame in frames.items():
        for row in frame.itertuples(index=False):
            reading = f"**{row.reading}**" if row.reading == PRIMARY else f"`{row.reading}`"
            if bool(getattr(row, "extra_seeds", False)):
                reading += " (extra seeds)"
            lines.append(f"| [{figure}]({figure}/README.md) | {row.claim_id} | {reading} | "
                         f"{_cell(row.dissertation)} | {_cell(row.measured)} | {interval_text(row)} | "
                         f"{verdict_text(row)} | {row.scale} | {row.runs} |")
    index = out_dir / "README.md"
    out_dir.mkdir(parents=True, exist_ok=True)
    index.write_text("\n".join(lines) + "\n")
    return index


def _scales_of(report_dir: Path) -> set:
    """The scale a report without claims was rendered at, read from its README's Scale line."""
    readme = Path(report_dir) / "README.md"
    text = readme.read_text(encoding="utf-8") if readme.exists() else ""
    return {scale for scale in PROFILES if f"Scale: **{scale}**" in text}


def _log_report_run(figure: str, target: Path, runs: Runs) -> None:
    """The report as an MLflow run (``sbrl.kind=report``) with every file the report wrote:
    its figures (the readings' and the studies' too), tables and README."""
    client = tracking.client()
    exp_id = tracking.ensure_experiment(client, figure)
    run = tracking.with_retry(
        client.create_run, exp_id, run_name=f"report-{runs.profile}",
        tags={tracking.TAG_KIND: "report", tracking.TAG_FIGURE: figure, tracking.TAG_PROFILE: runs.profile,
              tracking.TAG_GIT: tracking.git_commit(),
              tracking.NOTE: f"Rendered report of {figure} from {len(runs)} {runs.profile} runs."},
    )
    status = "FAILED"
    try:
        for path in sorted(p for p in target.iterdir() if p.is_file()):
            tracking.with_retry(client.log_artifact, run.info.run_id, str(path))
        status = "FINISHED"
    finally:
        tracking.with_retry(client.set_terminated, run.info.run_id, status=status)
