"""The index's overview of every figure's verdicts, computed from the reports' claims.csv alone.

:func:`sbrl.report.write_index` calls these, so that ``reports/README.md`` and
``reports/overview.png`` can be regenerated without the runs (``python -m sbrl.report
--index``): everything here reads the claims.csv files the reports wrote.

- :func:`dissertation_order`: the figures in the order of CATALOGUE.md's sections, which
  follow the dissertation (table-4.1 after fig-4.7, fig-6.5 after §6.3.3's box2d-practice).
- :func:`summary_lines`: one row per figure — its claims, the holds / fails / inconclusive
  counts under the primary reading on the text's seeds and, where run, on extra seeds — and
  a one-line reason (:func:`reason`): the worst failing claim's statistic against its
  threshold, else the inconclusive claim nearest to a verdict, else the holding claim
  nearest to its threshold.
- :func:`overview_figure`: a forest plot, one row per claim of the primary reading, its
  statistic and 95% interval as a relative margin to its threshold (:func:`relative_margin`),
  coloured by verdict.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import pandas as pd

from sbrl.report.verdicts import Threshold

#: the verdicts of a summary row, in the order its counts are shown
COUNTED = ("holds", "fails", "inconclusive")
#: the forest plot's colour of each verdict
VERDICT_COLORS = {"holds": "tab:green", "fails": "tab:red", "inconclusive": "tab:orange", "undecided": "tab:gray"}
_SECTION = re.compile(r"^###\s+(\S+)\s+—", re.M)  # CATALOGUE.md's "### fig-3.1 — title"


def dissertation_order(catalogue: Optional[Path] = None) -> List[str]:
    """The figure ids of CATALOGUE.md's sections, in its (the dissertation's) order."""
    from sbrl.report import CATALOGUE

    return _SECTION.findall(Path(catalogue or CATALOGUE).read_text(encoding="utf-8"))


def figure_sort_key(order: Sequence[str]):
    """A sort key for figure ids: their place in ``order``; ids not in it after them, by name."""
    place = {figure: i for i, figure in enumerate(order)}
    return lambda figure: (0, place[figure], "") if figure in place else (1, 0, figure)


def _numeric(frame: pd.DataFrame) -> pd.DataFrame:
    """claims.csv's numbers as floats and its flags as bools (an empty claims.csv reads as text)."""
    frame = frame.copy()
    for column in ("value", "ci_low", "ci_high", "seeds_needed", "runs"):
        if column in frame:
            frame[column] = pd.to_numeric(frame[column], errors="coerce")
    for column in ("primary", "extra_seeds"):
        if column in frame:
            frame[column] = frame[column].map(lambda v: str(v).strip().lower() == "true")
    return frame


def primary_rows(claims: pd.DataFrame, extra: bool) -> pd.DataFrame:
    """The primary reading's rows, on the text's seeds (``extra=False``) or on extra seeds."""
    claims = _numeric(claims)
    if claims.empty:
        return claims
    primary = claims["primary"] if "primary" in claims else claims["reading"].eq("primary")
    extra_rows = claims["extra_seeds"] if "extra_seeds" in claims else pd.Series(False, index=claims.index)
    return claims[primary & (extra_rows == extra)]


def final_rows(claims: pd.DataFrame) -> pd.DataFrame:
    """One primary-reading row per claim: its extra-seeds row where there is one (the larger
    sample), else its row on the text's seeds; column ``on_extra`` says which."""
    text, extra = primary_rows(claims, False), primary_rows(claims, True)
    text = text.assign(on_extra=False)
    if extra.empty:
        return text
    extra = extra.assign(on_extra=True).set_index("claim_id")
    rows = [extra.loc[[cid]].reset_index().iloc[0] if cid in extra.index else row
            for cid, row in text.set_index("claim_id", drop=False).iterrows()]
    return pd.DataFrame(rows).reset_index(drop=True)


def relative_margin(row) -> Tuple[float, float, float]:
    """A claim's statistic and its interval ends as signed margins to its threshold (positive
    on the claim's side: :meth:`Threshold.margin`), divided by the claim's own scale, the
    largest magnitude among the threshold and the interval's ends. Every row then lies in
    [−2, 2], 0 is the threshold, a margin's sign says which side the value is on, and an
    interval straddles 0 exactly when the claim is inconclusive. Returns (value, low, high),
    low ≤ high; NaNs for a row without a statistic."""
    try:
        threshold = Threshold.parse(str(row.threshold))
    except ValueError:
        return (np.nan,) * 3
    ends = np.array([row.value, row.ci_low, row.ci_high], dtype=float)
    if np.isnan(ends).any():
        return (np.nan,) * 3
    finite = ends[np.isfinite(ends)]
    scale = max([abs(threshold.value), *np.abs(finite)]) or 1.0
    value, a, b = (threshold.margin(x) / scale for x in ends)
    return float(value), float(min(a, b)), float(max(a, b))


def reason(claims: pd.DataFrame) -> str:
    """Why the figure's verdicts are what they are, from its claims.csv: the worst failing
    claim (the most negative relative margin of its interval's near end), else the
    inconclusive claim nearest to a verdict (fewest seeds needed), else the holding claim
    nearest to its threshold. Extra-seeds verdicts replace the text's where run."""
    from sbrl.report import interval_text, verdict_text

    rows = final_rows(claims)
    if rows.empty:
        return "no measured claim: the text states none for this figure"
    margins = {i: relative_margin(r) for i, r in rows.iterrows()}

    def near_end(i):  # the interval's end nearest to (or across) the threshold
        value, low, high = margins[i]
        return low if value >= 0 else high

    def said(i, what: str) -> str:
        row = rows.loc[i]
        where = " (extra seeds)" if row.on_extra else ""
        return f"{what} {row.claim_id}{where}: {interval_text(row)}"

    verdicts = rows["verdict"].astype(str)
    failing = [i for i in rows.index if verdicts[i] == "fails"]
    if failing:
        worst = min(failing, key=lambda i: margins[i][2] if not np.isnan(margins[i][2]) else 0.0)
        return said(worst, "worst failing:")
    open_ = [i for i in rows.index if verdicts[i] == "inconclusive"]
    if open_:
        nearest = min(open_, key=lambda i: rows.loc[i, "seeds_needed"] if not pd.isna(rows.loc[i, "seeds_needed"])
                      else np.inf)
        row = rows.loc[nearest]
        return said(nearest, "nearest to a verdict:") + f", {verdict_text(row).split('(', 1)[-1].rstrip(')')}"
    holding = [i for i in rows.index if verdicts[i] == "holds"]
    if holding:
        closest = min(holding, key=lambda i: near_end(i))
        return said(closest, "every claim holds; nearest to its threshold:")
    return "no claim decided: " + "; ".join(f"{r.claim_id} {r.verdict}" for r in rows.itertuples())


def _counts(rows: pd.DataFrame) -> str:
    if rows.empty:
        return "—"
    counts = rows["verdict"].astype(str).value_counts() if not rows.empty else pd.Series(dtype=int)
    text = " / ".join(str(int(counts.get(v, 0))) for v in COUNTED)
    other = int(len(rows) - sum(counts.get(v, 0) for v in COUNTED))
    return text + (f" (+{other} undecided)" if other else "")


def summary_lines(frames: Dict[str, pd.DataFrame]) -> List[str]:
    """The index's per-figure table: figure id → its claims.csv rows (of the index's scale)."""
    from sbrl.report import _cell

    lines = ["| figure | claims | holds / fails / inconclusive | with extra seeds | why |", "|---|---|---|---|---|"]
    for figure, claims in frames.items():
        text, extra = primary_rows(claims, False), primary_rows(claims, True)
        more = (f"{_counts(extra)} ({len(extra)} of {len(text)} claims, {int(extra['runs'].max())} runs)"
                if not extra.empty else "—")
        lines.append(f"| [{figure}]({figure}/README.md) | {len(text)} | {_counts(text)} | {more} | "
                     f"{_cell(reason(claims))} |")
    return lines


def overview_figure(frames: Dict[str, pd.DataFrame], scale: str):
    """The forest plot of every claim of the primary reading (module docstring); extra-seeds
    intervals drawn beside their claim's, thinner. Returns a matplotlib Figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    rows = []  # (label, figure, (value, low, high), verdict, extra (value, low, high, verdict) or None)
    for figure, claims in frames.items():
        extra = primary_rows(claims, True).set_index("claim_id") if not primary_rows(claims, True).empty else None
        for r in primary_rows(claims, False).itertuples(index=False):
            more = None
            if extra is not None and r.claim_id in extra.index:
                e = extra.loc[r.claim_id]
                more = (*relative_margin(e), str(e.verdict))
            rows.append((r.claim_id, figure, relative_margin(r), str(r.verdict), more))
    height = max(3.0, 0.19 * len(rows) + 1.4)
    fig, ax = plt.subplots(figsize=(7.3, height))
    ys = np.arange(len(rows))[::-1]
    for y, (_, _, (value, low, high), verdict, more) in zip(ys, rows):
        if np.isnan(value):  # undecided: no statistic
            ax.plot([0], [y], marker="x", color=VERDICT_COLORS["undecided"])
            continue
        color = VERDICT_COLORS.get(verdict, "k")
        ax.plot([low, high], [y, y], color=color, linewidth=2.2, solid_capstyle="butt")
        ax.plot([value], [y], marker="o", color=color, markersize=4)
        if more is not None and not np.isnan(more[0]):
            c = VERDICT_COLORS.get(more[3], "k")
            ax.plot([more[1], more[2]], [y - 0.32, y - 0.32], color=c, linewidth=1.0)
            ax.plot([more[0]], [y - 0.32], marker="D", color=c, markersize=2.8, markerfacecolor="white")
    ax.axvline(0, color="k", linewidth=0.8)
    previous = None
    for y, (_, figure, *_) in zip(ys, rows):  # a line between figures
        if previous is not None and figure != previous:
            ax.axhline(y + 0.5, color="0.85", linewidth=0.6)
        previous = figure
    ax.set_yticks(ys)
    ax.set_yticklabels([label for label, *_ in rows], fontsize=6.5)
    ax.set_ylim(-0.8, len(rows) - 0.3)
    ax.set_xlim(-2.05, 2.05)
    ax.set_xlabel("margin to the threshold ÷ the claim's scale (max |threshold|, |interval end|); "
                  "> 0: the claim's side", fontsize=7.5)
    ax.tick_params(axis="x", labelsize=7.5)
    handles = [Line2D([], [], color=VERDICT_COLORS[v], linewidth=2.2, marker="o", markersize=4, label=v)
               for v in COUNTED]
    handles.append(Line2D([], [], color="k", linewidth=1.0, marker="D", markersize=2.8, markerfacecolor="white",
                          label="with extra seeds"))
    ax.set_title(f"Every claim under the primary reading ({scale} runs): statistic and 95% interval",
                 fontsize=8.5)
    ax.grid(axis="x", color="0.92", linewidth=0.6)
    ax.set_axisbelow(True)
    legend_height = 0.35 / height  # the legend's strip below the axes, as a share of the figure
    fig.legend(handles=handles, fontsize=7, loc="lower center", ncol=4, frameon=False)
    fig.tight_layout(rect=(0, legend_height, 1, 1))
    return fig


def write_overview(frames: Dict[str, pd.DataFrame], path: Path, scale: str) -> Optional[Path]:
    """``overview.png`` at ``path``, or nothing (and an old one removed) if no figure has a claim."""
    import matplotlib.pyplot as plt

    if not any(not primary_rows(c, False).empty for c in frames.values()):
        Path(path).unlink(missing_ok=True)
        return None
    fig = overview_figure(frames, scale)
    fig.savefig(path, dpi=120, metadata={"Software": None})
    plt.close(fig)
    return Path(path)
