"""Studies: named, versioned sweeps of one experiment over settings the text does not fix.

A study is a file ``conf/study/<name>.yaml`` (a Hydra config group, ``python -m sbrl -m
study=<name>``, ``make study-<name>``). It overrides ``/experiment`` with the experiment it
studies and holds

- ``study``: ``name`` (the file's), ``version``, ``parameters`` (the one or two config paths
  it sweeps), ``claims`` (the claim ids it informs), and optionally ``diagnostic``
  (``{metric: final_n_rv, arm: rvm, text: 11.5}``: a final metric reported beside the
  dissertation's value, e.g. the number of RVs);
- ``hydra.sweeper.params``: its arms, its own seeds (pilot seeds, 100 and up: never a verdict
  row), ``reading``, and each parameter's values: the grid.

Its runs carry the tags ``sbrl.study`` (the name), ``sbrl.study_version`` and
``sbrl.study.<path>`` (each swept value). A figure's report renders them only in its
"Studies" section: for each value of the grid, the runs of exactly that config
(:mod:`sbrl.report.selection`, with ``study=<name>`` and the value as extra overrides) go
through the figure's own ``report()``, so each informed claim's statistic and 95% interval
are computed as for the verdict, by the same code and bootstrap. The rows are written to
``sensitivity.csv`` and drawn in ``study-<name>.png``.
"""

from __future__ import annotations

import dataclasses
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import pandas as pd

from sbrl import REPO_ROOT, tracking

STUDY_DIR = REPO_ROOT / "conf" / "study"
SENSITIVITY_COLUMNS = ["study", "parameter", "value", "claim_id", "statistic", "ci_low", "ci_high", "n_rv",
                       "text_n_rv", "seeds"]
#: Keys of a study's sweep that are not its parameters.
_SWEEP_KEYS = ("arm", "seed", "reading")


@dataclass(frozen=True)
class Study:
    """One conf/study/<name>.yaml, read as data."""

    name: str
    version: int
    experiment: str
    parameters: Tuple[str, ...]
    grid: Dict[str, Tuple[str, ...]]  # parameter path → its values as override texts
    seeds: Tuple[int, ...]
    arms: Tuple[str, ...]
    claims: Tuple[str, ...]
    description: str
    diagnostic: Optional[dict] = None
    #: Arms the claims compare the swept arms with, run at the experiment's own config on the
    #: study's seeds (``python -m sbrl -m experiment=<e> arm=... seed=...``: :func:`baseline_sweep`).
    baselines: Tuple[str, ...] = ()
    seed_text: str = "0"  # the seeds as the sweep writes them (``range(100,105)``)

    @property
    def parameter(self) -> str:
        return " × ".join(self.parameters)


def _values(text) -> Tuple[str, ...]:
    """A sweep's comma list (``0.1,0.3,1``) or ``range(a,b)`` as override texts."""
    from sbrl.app import _expand

    return tuple(job[0].split("=", 1)[1] for job in _expand([f"x={text}"]))


def load_study(path: Path) -> Study:
    import yaml

    from sbrl.app import _comment  # a config file's leading comment, as --help reads it

    data = yaml.safe_load(path.read_text()) or {}
    experiment = None
    for entry in data.get("defaults") or []:
        if isinstance(entry, dict):
            for key, value in entry.items():
                if key.split()[-1].strip("/") == "experiment":
                    experiment = str(value)
    study = data.get("study") or {}
    params = ((data.get("hydra") or {}).get("sweeper") or {}).get("params") or {}
    parameters = tuple(str(p) for p in study.get("parameters") or [])
    missing = [p for p in parameters if p not in params]
    if experiment is None or missing or study.get("name") != path.stem:
        raise ValueError(f"{path.name}: a study overrides /experiment, is named as its file and sweeps each of its "
                         f"parameters in hydra.sweeper.params (missing: {missing or 'none'})")
    return Study(name=path.stem, version=int(study.get("version", 1)), experiment=experiment, parameters=parameters,
                 grid={p: _values(params[p]) for p in parameters},
                 seeds=tuple(int(s) for s in _values(params.get("seed", "0"))),
                 arms=tuple(a.rsplit("/", 1)[-1] for a in _values(params.get("arm", ""))) if params.get("arm") else (),
                 claims=tuple(study.get("claims") or ()), description=_comment(path),
                 diagnostic=dict(study["diagnostic"]) if study.get("diagnostic") else None,
                 baselines=tuple(str(a) for a in study.get("baselines") or ()),
                 seed_text=str(params.get("seed", "0")))


def studies_of(experiment: str) -> List[Study]:
    """The studies of an experiment, by name."""
    return [s for s in (load_study(p) for p in sorted(STUDY_DIR.glob("*.yaml"))) if s.experiment == experiment]


def baseline_sweep(name: str) -> str:
    """The overrides of a study's baseline sweep (``experiment=fig_4_3 arm=fig_4_3/nn,fig_4_3/gptd
    seed=range(100,105) reading=primary``), or "" if it has no baselines."""
    study = load_study(STUDY_DIR / f"{name}.yaml")
    if not study.baselines:
        return ""
    arms = ",".join(f"{study.experiment}/{arm}" for arm in study.baselines)
    return f"experiment={study.experiment} arm={arms} seed={study.seed_text} reading=primary"


def study_names() -> List[str]:
    return [p.stem for p in sorted(STUDY_DIR.glob("*.yaml"))]


def figure_of(name: str) -> str:
    """The figure id a study's runs are logged under (``make study-<name>`` renders it)."""
    from sbrl.report import _experiment_specs

    study = load_study(STUDY_DIR / f"{name}.yaml")
    return next(fig for fig, (exp, _) in _experiment_specs().items() if exp == study.experiment)


# --------------------------------------------------------------------------------------
# Rendering
# --------------------------------------------------------------------------------------
def _number(text: str) -> Optional[float]:
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def _same_value(a: str, b: str) -> bool:
    x, y = _number(a), _number(b)
    return (x == y) if x is not None and y is not None else str(a) == str(b)


def _seeds_text(seeds: Sequence[int]) -> str:
    seeds = sorted(set(int(s) for s in seeds))
    if not seeds:
        return ""
    if seeds == list(range(seeds[0], seeds[-1] + 1)) and len(seeds) > 2:
        return f"{seeds[0]}-{seeds[-1]}"
    return " ".join(str(s) for s in seeds)


@dataclass
class StudyRender:
    study: Study
    rows: pd.DataFrame  # SENSITIVITY_COLUMNS plus verdict, threshold
    left_out: "object"  # selection.LeftOut of the study's runs
    figure: "object"  # a matplotlib Figure, or None without rows
    published: Dict[str, str]  # parameter → its value in the experiment's own config
    #: The values the pilot protocol picks from these runs (:func:`choices`): name → (value,
    #: the rule, what decided it).
    choices: Dict[str, Tuple[str, str, str]] = dataclasses.field(default_factory=dict)


def choices(study: Study, rows: pd.DataFrame, limits, published: Optional[Dict[str, str]] = None
            ) -> Dict[str, Tuple[str, str, str]]:
    """The two settings the pilot runs choose (on the study's pilot seeds only, never on the
    seeds that decide a verdict):

    - ``pilot_tuned``: the value whose runs score best on the study's deciding claim (its
      first claim: the figure's main learning claim), best meaning furthest to the claim's
      side of its threshold — the text's "best from our pilot tests". Where several values
      tie for the best (a statistic that no value moves), the published one among them, else
      the one nearest it (in log ratio): pilots that do not discriminate keep the text's
      setting (``published``: :func:`_published`, computed when not given);
    - ``rv_calibrated`` (a study whose diagnostic carries the text's RV count): the value whose
      mean final RV count is nearest the text's, in log ratio. Sparsity claims under it are
      calibrated, not evidence.
    """
    out: Dict[str, Tuple[str, str, str]] = {}
    decides = study.claims[0]
    mine = rows[(rows["claim_id"] == decides) & rows["statistic"].notna()]
    if len(mine) and decides in limits:
        sign = 1.0 if limits[decides].side in (">", ">=") else -1.0
        score = sign * mine["statistic"].to_numpy(float)
        tied = mine[score == score.max()]
        rule = f"the best {decides} statistic over the grid ({limits[decides]} holds)"
        if len(tied) > 1:
            best = tied.iloc[_nearest_published(study, tied["value"], published)]
            rule += f"; {len(tied)} values tie, so the published one or the nearest to it"
        else:
            best = tied.iloc[0]
        out["pilot_tuned"] = (best["value"], rule,
                              f"{best['statistic']:.3g} [{best['ci_low']:.3g}, {best['ci_high']:.3g}] on seeds "
                              f"{best['seeds']}")
    rv = rows.drop_duplicates("value")
    rv = rv[rv["n_rv"].notna() & (rv["n_rv"] > 0) & rv["text_n_rv"].notna()]
    if len(rv):
        gap = np.abs(np.log(rv["n_rv"].to_numpy(float) / rv["text_n_rv"].to_numpy(float)))
        near = rv.iloc[int(np.argmin(gap))]
        out["rv_calibrated"] = (near["value"], f"the mean final RV count nearest the text's {near['text_n_rv']:g} "
                                               "(in log ratio)",
                                f"{near['n_rv']:.3g} RVs on seeds {near['seeds']}")
    return out


def _nearest_published(study: Study, values: pd.Series, published: Optional[Dict[str, str]]) -> int:
    """The position in ``values`` (a grid's value texts, ``a × b`` for two parameters) of the
    one nearest the published setting: summed |log ratio| over the parameters (equal: 0)."""
    published = _published(study, "paper") if published is None else published
    own = [float(published[p]) for p in study.parameters] if all(p in published for p in study.parameters) else None
    if own is None:
        return 0
    gaps = [sum(abs(np.log(float(v) / o)) if float(v) > 0 and o > 0 else abs(float(v) - o)
                for v, o in zip(str(text).split(" × "), own)) for text in values]
    return int(np.argmin(gaps))


def render_study(study: Study, runs, module, limits) -> StudyRender:
    """Select the study's runs value by value, run the figure's ``report()`` on each, and
    collect each informed claim's statistic, interval and verdict and the diagnostic."""
    from sbrl.report import claim_row
    from sbrl.report.selection import Expected, LeftOut, select

    left_out = LeftOut()
    frame = runs.studies
    mine = frame[frame[f"tags.{tracking.TAG_STUDY}"] == study.name] if len(frame) else frame
    value_columns = [f"tags.{tracking.TAG_STUDY_VALUE}{p}" for p in study.parameters]
    arm_option = getattr(module, "arm_option", None)
    rows, in_grid = [], np.zeros(len(mine), dtype=bool)
    baselines = runs.pilot  # the experiment's own configs on pilot seeds
    if study.baselines and len(baselines):
        baselines = baselines[baselines["arm"].isin(study.baselines) & baselines["seed"].isin(study.seeds)]
        baselines = select(baselines, Expected(study.experiment, runs.profile, (), arm_option), left_out)
    else:
        baselines = baselines.iloc[0:0]
    for combo in _product([study.grid[p] for p in study.parameters]):
        match = np.array(mine["seed"].isin(study.seeds), dtype=bool) if len(mine) else np.zeros(0, dtype=bool)
        for column, value in zip(value_columns, combo):
            match &= (mine[column].map(lambda v, value=value: _same_value(v, value)).to_numpy()
                      if column in mine else False)
        in_grid |= match
        if not match.any():
            continue
        extra = [f"study={study.name}"] + [f"{p}={v}" for p, v in zip(study.parameters, combo)]
        chosen = select(mine[match], Expected(study.experiment, runs.profile, extra, arm_option), left_out)
        if chosen.empty:
            continue
        sub = dataclasses.replace(runs, frame=pd.concat([chosen, baselines], ignore_index=True)
                                  .sort_values(["arm", "seed"]).reset_index(drop=True))
        rendered = module.report(sub)
        _close(rendered.figure)
        n_rv, text_n_rv = _diagnostic(study, sub)
        for claim in rendered.claims:
            if claim.claim_id not in study.claims:
                continue
            row = claim_row(claim, limits)
            rows.append({"study": study.name, "parameter": study.parameter, "value": " × ".join(combo),
                         "claim_id": claim.claim_id, "statistic": row["value"], "ci_low": row["ci_low"],
                         "ci_high": row["ci_high"], "n_rv": n_rv, "text_n_rv": text_n_rv,
                         "seeds": _seeds_text(chosen["seed"]), "verdict": row["verdict"],
                         "threshold": row["threshold"], "what": row["statistic"]})
    if (~in_grid).any():  # runs of values or seeds no longer in the study's grid
        left_out.other_settings["values or seeds outside the study's grid"] += int((~in_grid).sum())
    published = _published(study, runs.profile)
    data = pd.DataFrame(rows, columns=SENSITIVITY_COLUMNS + ["verdict", "threshold", "what"])
    return StudyRender(study, data, left_out, _plot(study, data, published, limits) if rows else None, published,
                       choices(study, data, limits, published))


def _product(grids):
    import itertools

    return list(itertools.product(*grids))


def _close(fig) -> None:
    import matplotlib.pyplot as plt

    if fig is not None:
        plt.close(fig)


def _diagnostic(study: Study, runs) -> Tuple[float, float]:
    """(mean of the diagnostic metric over the diagnostic arm's runs, the text's value); NaN
    where the study names none."""
    diag = study.diagnostic or {}
    metric = diag.get("metric")
    if not metric or f"metrics.{metric}" not in runs.frame:
        return np.nan, float(diag.get("text", np.nan)) if diag else np.nan
    frame = runs.frame if not diag.get("arm") else runs.of_arm(str(diag["arm"]))
    values = frame[f"metrics.{metric}"].dropna()
    return (float(values.mean()) if len(values) else np.nan), float(diag.get("text", np.nan))


def _published(study: Study, profile: str) -> Dict[str, str]:
    """Each parameter's value in the experiment's own config (the published setting, or ours
    where the text gives none), for its first arm."""
    from omegaconf import OmegaConf

    from sbrl.app import ConfigError, compose_job

    arm = study.arms[0] if study.arms else None
    try:
        cfg = compose_job([f"experiment={study.experiment}", f"profile={profile}"]
                          + ([f"arm={study.experiment}/{arm}"] if arm else []))
    except ConfigError:
        return {}
    return {p: str(OmegaConf.select(cfg, p)) for p in study.parameters}


def _plot(study: Study, data: pd.DataFrame, published: Dict[str, str], limits):
    """One panel per informed claim (its statistic and 95% interval at each value, the
    threshold as a line, the experiment's own value marked) and one for the diagnostic."""
    import matplotlib.pyplot as plt

    claims = [c for c in study.claims if c in set(data["claim_id"])]
    has_diag = data["n_rv"].notna().any()
    n = len(claims) + bool(has_diag)
    ncols = min(n, 2)  # two panels a row: readable at a page's width
    nrows = -(-n // ncols)
    fig, grid = plt.subplots(nrows, ncols, figsize=(5.4 * ncols, 3.9 * nrows), squeeze=False)
    for ax in grid.flat[n:]:
        ax.set_visible(False)
    axes = [list(grid.flat)]
    values = list(dict.fromkeys(data["value"]))
    numeric = len(study.parameters) == 1 and all(_number(v) is not None for v in values)
    xs = [float(v) for v in values] if numeric else list(range(len(values)))
    log_x = numeric and min(xs) > 0 and max(xs) / min(xs) >= 10
    where = dict(zip(values, xs))
    for ax, claim_id in zip(axes[0], claims):
        rows = data[data["claim_id"] == claim_id]
        x = [where[v] for v in rows["value"]]
        y = rows["statistic"].to_numpy(float)
        err = np.vstack([y - rows["ci_low"].to_numpy(float), rows["ci_high"].to_numpy(float) - y])
        colours = [{"holds": "tab:green", "fails": "tab:red"}.get(v, "tab:orange") for v in rows["verdict"]]
        ax.errorbar(x, y, yerr=np.nan_to_num(err), fmt="none", ecolor="0.4", capsize=3)
        ax.scatter(x, y, c=colours, zorder=3)
        if claim_id in limits:
            ax.axhline(limits[claim_id].value, color="k", linestyle=":", linewidth=1,
                       label=f"threshold {limits[claim_id]}")
        _mark_published(ax, study, published, where, numeric)
        ax.set_title(claim_id, fontsize=10)
        ax.set_ylabel(textwrap.fill(rows["what"].iloc[0], 45), fontsize=7)
        _x_axis(ax, study, values, xs, numeric, log_x)
        ax.legend(fontsize=7)
    if has_diag:
        ax = axes[0][n - 1]
        rows = data.drop_duplicates("value")
        ax.plot([where[v] for v in rows["value"]], rows["n_rv"], "o-", color="tab:blue", label="ours (mean)")
        text = rows["text_n_rv"].dropna()
        if len(text):
            ax.axhline(float(text.iloc[0]), color="tab:purple", linestyle="--", label="dissertation")
        _mark_published(ax, study, published, where, numeric)
        metric = (study.diagnostic or {}).get("metric", "")
        arm = (study.diagnostic or {}).get("arm")
        ax.set_ylabel(f"{metric}, mean over runs" + (f" of {arm}" if arm else ""), fontsize=8)
        ax.set_title("diagnostic", fontsize=10)
        _x_axis(ax, study, values, xs, numeric, log_x)
        ax.legend(fontsize=7)
    fig.suptitle(f"study {study.name} (v{study.version}): {study.parameter}", fontsize=10)
    fig.tight_layout()
    return fig


def _mark_published(ax, study, published, where, numeric) -> None:
    value = published.get(study.parameters[0]) if len(study.parameters) == 1 else None
    if value is None:
        return
    x = float(value) if numeric and _number(value) is not None else where.get(value)
    if x is not None:
        ax.axvline(x, color="0.6", linestyle="--", linewidth=1, label=f"experiment's own ({value})")


def _x_axis(ax, study, values, xs, numeric, log_x) -> None:
    """Ticks at the grid's values, labelled as the study writes them."""
    if log_x:
        ax.set_xscale("log")
    ax.set_xticks(xs, values, rotation=0 if numeric else 30, fontsize=7)
    ax.minorticks_off()
    ax.set_xlabel(study.parameter)


def study_sentence(r: StudyRender, claim_id: str, confirmed=None, tuned_runs=None) -> str:
    """The one sentence a failing or inconclusive claim's note ends with, computed from a
    study's rows: where in the scanned range the claim holds on the pilot seeds, or that it
    holds nowhere there (with the best value); "" if the study has no row of the claim.
    ``confirmed``: the claim's row (claims.csv) under ``pilot_tuned`` on the paper seeds, and
    ``tuned_runs`` those runs: the sentence then says what the chosen value gives there."""
    from sbrl.report import _num

    rows = r.rows[(r.rows["claim_id"] == claim_id) & r.rows["statistic"].notna()]
    if rows.empty:
        return ""
    s = r.study
    held = rows[rows["verdict"] == "holds"]
    seeds = _seeds_text(s.seeds)
    scanned = ", ".join(dict.fromkeys(r.rows["value"]))
    if held.empty:
        from sbrl.report.verdicts import Threshold

        side = Threshold.parse(str(rows["threshold"].iloc[0])).side
        sign = 1.0 if side in (">", ">=") else -1.0
        best = rows.iloc[int(np.argmax(sign * rows["statistic"].to_numpy(float)))]
        where = (f"holds nowhere in the scanned range of {s.parameter} ({scanned}) on the pilot seeds {seeds} "
                 f"(best: {_num(best['statistic'])} [{_num(best['ci_low'])}, {_num(best['ci_high'])}] at "
                 f"{s.parameter} = {best['value']})")
    else:
        where = (f"holds on the pilot seeds {seeds} at {s.parameter} = {', '.join(held['value'])} "
                 f"(scanned: {scanned})")
    return f"Study `{s.name}`: {where}; {_confirmation(s, confirmed, tuned_runs)}."


def _confirmation(s: Study, confirmed, tuned_runs) -> str:
    """What the paper seeds say at the value ``pilot_tuned`` runs (its values read off the
    runs' params), or that they have not been run."""
    from sbrl.report import _num

    if confirmed is None or tuned_runs is None or pd.isna(confirmed.get("value")):
        return "not yet run on the paper seeds"
    values = " × ".join("/".join(v for arm in s.arms for v in tuned_runs.param_values(p, arm)) or "?"
                        for p in s.parameters)
    seeds = _seeds_text(tuned_runs.frame["seed"])
    verdict = {"holds": "holds", "fails": "fails"}.get(str(confirmed["verdict"]), "is inconclusive")
    return (f"on the paper seeds {seeds} at {s.parameter} = {values} (reading `pilot_tuned`) it {verdict}: "
            f"{_num(confirmed['value'])} [{_num(confirmed['ci_low'])}, {_num(confirmed['ci_high'])}]")


def studies_markdown(renders: Sequence[StudyRender]) -> List[str]:
    """The report's "Studies" section."""
    if not renders:
        return []
    lines = ["", "## Studies", "",
             "Sweeps over settings the text does not fix, on their own seeds (conf/study/); their runs never "
             "enter a verdict above. Each value's claims are computed by this figure's own report code on that "
             "value's runs. Data: [sensitivity.csv](sensitivity.csv).", ""]
    for r in renders:
        lines += [f"### Study `{r.study.name}` (version {r.study.version})", ""] + study_markdown(r) + [""]
    while lines and not lines[-1]:  # the report adds its own blank line after a section
        lines.pop()
    return lines


def study_markdown(r: StudyRender) -> List[str]:
    """One study's part: its question, grid and seeds, its figure, one row per (value,
    claim), and the pilot protocol's choices."""
    from sbrl.report import _cell, _num

    s = r.study
    grid = "; ".join(f"`{p}` ∈ {{{', '.join(s.grid[p])}}}" for p in s.parameters)
    own = ", ".join(f"`{p}` = {v}" for p, v in r.published.items())
    base = f"; compared with {', '.join(s.baselines)} at the experiment's own config on the same seeds" \
        if s.baselines else ""
    lines = [s.description, "",
             f"Grid: {grid}; seeds {_seeds_text(s.seeds)}; arms {', '.join(s.arms) or 'the experiment’s'}{base}. "
             f"The experiment's own setting: {own or 'not composed'}. Run: `make study-{s.name}`.", ""]
    if r.left_out:
        lines += [f"Runs of this study {r.left_out.text()}.", ""]
    if r.rows.empty:
        return lines + ["No FINISHED runs of this study's configs yet."]
    lines += [f"![{s.name}](study-{s.name}.png)", "",
              "| value | claim | statistic [95% CI] vs threshold | verdict at this value | final RVs (ours / text) | seeds |",
              "|---|---|---|---|---|---|"]
    for row in r.rows.itertuples(index=False):
        stat = "" if pd.isna(row.statistic) else \
            f"{_num(row.statistic)} [{_num(row.ci_low)}, {_num(row.ci_high)}] vs {row.threshold}"
        rv = "" if pd.isna(row.n_rv) else _num(row.n_rv)
        if not pd.isna(row.text_n_rv):
            rv += f" / {_num(row.text_n_rv)}"
        lines.append(f"| {_cell(row.value)} | {row.claim_id} | {_cell(stat)} | {row.verdict} | {rv} | {row.seeds} |")
    if r.choices:
        lines.append("")
    for name, (value, rule, why) in r.choices.items():
        lines.append(f"- `{name}`: {s.parameter} = {value} — {rule}: {why}.")
    return lines


# --------------------------------------------------------------------------------------
# The derived readings: ``python -m sbrl.report.studies --derive``
# --------------------------------------------------------------------------------------
#: The committed pilot results the derived readings are chosen from (``make study-<name>``
#: renders a study; ``python -m sbrl.report.studies NAME --out reports/studies`` writes it here).
COMMITTED_STUDIES = REPO_ROOT / "reports" / "studies"
READING_DIR = REPO_ROOT / "conf" / "reading"
#: What each derived reading interprets, for its file's leading comment.
DERIVED_READINGS = {
    "pilot_tuned": (
        'The settings the text leaves open, chosen as the text chose its own: "The following parameters are '
        'selected from pilot testing" and "gamma_k = 1.0 was the best from our pilot tests" (section 4.2.2, '
        "pole balancing). Primary: the published setting, read on sbrl's standardised inputs. This reading: for "
        "each study (conf/study/), the grid value whose runs on the pilot seeds (100 and up, never a verdict's "
        "0-9) score best on the study's deciding claim, its first claim (the figure's main learning claim): "
        "furthest to the claim's side of its threshold."),
    "rv_calibrated": (
        'The sparsity the text reports: "the mean and median of the number of RVs are 11.5 and 10.5" (Table 4.1, '
        "section 4.3). Primary: the published setting. This reading: for each study whose diagnostic carries the "
        "text's RV count, the grid value whose mean final RV count on the pilot seeds is nearest the text's, in "
        "log ratio; the count is the study's diagnostic metric (fitted Q's n_rv: the target FA's bases, the "
        "snapshot bases the text's Figure 4.8 plots; practice's practice_n_basis: the practised basis). Its "
        "sparsity claims are calibrated on the count, not evidence of it."),
}


#: The claims that count RVM-RL's relevance vectors against the text's count. Under
#: ``rv_calibrated`` the setting was chosen to give that count, so there their verdict is
#: calibrated, not evidence.
SPARSITY_CLAIMS = ("C-4.1-sparser", "C-4.8-few-snapshots", "C-5.6-core-actions", "C-6.3-practice-rvs")
CALIBRATED = "calibrated, not evidence: rv_calibrated chose its setting on the pilot seeds to give the text's RV count."


def calibrated_note(claim_id: str, reading: str, note) -> str:
    """A claim's note under ``reading``: a sparsity claim under ``rv_calibrated`` begins with
    :data:`CALIBRATED`."""
    note = note if isinstance(note, str) else ""
    if reading != "rv_calibrated" or claim_id not in SPARSITY_CLAIMS:
        return note
    return f"{CALIBRATED} {note}".strip()


def _yaml_value(text: str):
    import yaml

    return yaml.safe_load(str(text))


def derived_readings(limits=None) -> Dict[str, str]:
    """The files conf/reading/<name>.yaml of the derived readings (``pilot_tuned``,
    ``rv_calibrated``), as text: for each study with committed pilot results
    (``reports/studies/<name>/sensitivity.csv``) one case per swept arm, when the job is of
    the study's figure and arm, setting each parameter to the value :func:`choices` picks.
    Their comments state each study's grid, every value's pilot statistic and RV count, the
    rule and the choice: what the report would say, fixed where the sweep reads it."""
    from sbrl.report import thresholds

    limits = thresholds() if limits is None else limits
    cases: Dict[str, List[str]] = {name: [] for name in DERIVED_READINGS}
    comments: Dict[str, List[str]] = {name: [] for name in DERIVED_READINGS}
    for name in study_names():
        path = COMMITTED_STUDIES / name / "sensitivity.csv"
        if not path.exists():
            continue
        study = load_study(STUDY_DIR / f"{name}.yaml")
        rows = pd.read_csv(path, dtype={"value": str})
        figure = figure_of(name)
        decides = study.claims[0]
        grid = rows[rows["claim_id"] == decides].drop_duplicates("value")
        pilot = "; ".join(f"{r.value}: {r.statistic:.3g}" + ("" if pd.isna(r.n_rv) else f", {r.n_rv:.3g} RVs")
                          for r in grid.itertuples(index=False))
        for reading, (value, rule, why) in choices(study, rows, limits).items():
            values = str(value).split(" × ")
            sets = ", ".join(f"{p}: {_yaml_value(v)!r}" for p, v in zip(study.parameters, values))
            for arm in study.arms:
                cases[reading].append(f"  - when: {{figure: {figure}, arm: {arm}}}\n    sets: {{{sets}}}")
            comments[reading].append(
                f"Study {name} (v{study.version}, {path.relative_to(REPO_ROOT)}): {study.parameter} over "
                f"{', '.join(grid['value'])} on seeds {grid['seeds'].iloc[0]}; {decides} statistic"
                f"{' and mean final RVs' if grid['n_rv'].notna().any() else ''} per value: {pilot}. Rule: {rule}. "
                f"Chosen: {study.parameter} = {value} ({why}).")
    out = {}
    for reading, text in DERIVED_READINGS.items():
        head = [f"# {line}" for line in textwrap.wrap(text, 94)]
        body = [f"# {line}" for c in comments[reading] for line in textwrap.wrap(c, 94)]
        out[reading] = "\n".join(
            ["# @package _global_", *head, "#", "# Written by `python -m sbrl.report.studies --derive` from the committed",
             "# pilot results; do not edit by hand (tests/test_selection.py checks it is current).", *body,
             f"reading: {reading}", "reading_cases:" + ("" if cases[reading] else " []"), *cases[reading]]) + "\n"
    return out


def write_derived_readings() -> List[Path]:
    """Write :func:`derived_readings` to conf/reading/; returns the files written."""
    written = []
    for reading, text in derived_readings().items():
        path = READING_DIR / f"{reading}.yaml"
        path.write_text(text)
        written.append(path)
    return written


# --------------------------------------------------------------------------------------
# A study on its own: ``python -m sbrl.report.studies NAME``
# --------------------------------------------------------------------------------------
STUDY_OUTPUTS = REPO_ROOT / "outputs" / "studies"


def render_alone(name: str, profile: str = "paper", out_dir: Optional[Path] = None) -> Path:
    """A study's Studies section, its sensitivity.csv and figure, from its runs alone, into
    ``outputs/studies/<name>/`` (or ``out_dir``): the pilot protocol reads a study before the
    paper seeds run, so this needs no verdict runs (the figure's report shows the same
    section once they exist). Returns the directory."""
    import importlib

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sbrl.report import _experiment_specs, load_runs, thresholds

    study = load_study(STUDY_DIR / f"{name}.yaml")
    figure = figure_of(name)
    module = importlib.import_module(str(_experiment_specs()[figure][1]["module"]))
    rendered = render_study(study, load_runs(figure, profile, studies_only=True), module, thresholds())
    target = Path(out_dir or STUDY_OUTPUTS) / name
    target.mkdir(parents=True, exist_ok=True)
    rendered.rows[SENSITIVITY_COLUMNS].to_csv(target / "sensitivity.csv", index=False)
    if rendered.figure is not None:
        rendered.figure.savefig(target / f"study-{name}.png", dpi=120, bbox_inches="tight")
        plt.close(rendered.figure)
    text = [f"# Study `{name}` of {figure} ({profile} runs, version {study.version})", ""] + study_markdown(rendered)
    (target / "README.md").write_text("\n".join(text) + "\n")
    return target


def main(argv=None) -> int:
    import argparse
    import logging
    import sys

    from sbrl import require_checkout
    from sbrl.report import NoRuns

    require_checkout("sbrl.report.studies")
    parser = argparse.ArgumentParser(prog="python -m sbrl.report.studies",
                                     description="Render one study from its runs alone (outputs/studies/NAME/), "
                                                 "or write the derived readings (--derive).")
    parser.add_argument("name", nargs="?", choices=study_names())
    parser.add_argument("--profile", choices=("paper", "smoke"), default="paper")
    parser.add_argument("--out", default=None)
    parser.add_argument("--derive", action="store_true",
                        help="write conf/reading/pilot_tuned.yaml and rv_calibrated.yaml from reports/studies/")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    if args.derive:
        for path in write_derived_readings():
            print(f"wrote {path.relative_to(REPO_ROOT)}")
        return 0
    if args.name is None:
        parser.error("a study NAME, or --derive")
    try:
        target = render_alone(args.name, args.profile, Path(args.out) if args.out else None)
    except NoRuns as err:
        print(f"sbrl.report.studies: {err}", file=sys.stderr)
        return 1
    print((target / "README.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
