"""Verdicts with their uncertainty: a claim is decided by a statistic over the runs, its 95%
interval from a stratified bootstrap over seeds, and the claim's threshold.

A figure's report states, for every claim, the **statistic** that decides it (in words, and
as a function of the per-run values of each arm it compares: :class:`Evidence`). The
interval resamples the runs of each arm independently (a stratified bootstrap, the arms
being the strata; :func:`scipy.stats.bootstrap` with ``paired=False``, percentile method).
The **threshold** is the claim's, written once in CATALOGUE.md's claim tables (the
``threshold`` column, e.g. ``> 0`` or ``>= 0.9``: :func:`thresholds`). Then (:func:`decide`)

- ``holds``: the whole interval lies on the claim's side of the threshold;
- ``fails``: the whole interval lies on the other side;
- ``inconclusive``: the interval straddles it. The report then says how many seeds would
  decide it at the observed spread (:attr:`Decision.seeds_needed`): the interval's reach
  from the estimate towards the threshold shrinks as 1/√n, so n' = n (reach / |value −
  threshold|)². An estimate above :data:`SEEDS_BOUND` seeds per arm reads "more seeds
  would not decide it": the estimate sits within the noise of the threshold.

Composite claims ("NN does not within 100 minibatches, and does by 200") are decided by
the smallest of their signed margins (:func:`margins`): each condition's distance to its
threshold, positive when it is met, so that the claim holds when the smallest is > 0.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, Optional, Sequence, Tuple

import numpy as np

LEVEL = 0.95
N_RESAMPLES = 2000
#: seeds per arm beyond which an inconclusive claim's estimate is not worth running: the
#: estimate sits so near its threshold that more seeds would not decide it
SEEDS_BOUND = 200
VERDICTS = ("holds", "fails", "inconclusive", "undecided")
_SIDES = {">": np.greater, ">=": np.greater_equal, "<": np.less, "<=": np.less_equal}


@dataclass(frozen=True)
class Threshold:
    """A claim's threshold: the claim holds when ``statistic <side> value``."""

    side: str
    value: float

    def __post_init__(self) -> None:
        if self.side not in _SIDES:
            raise ValueError(f"threshold side must be one of {sorted(_SIDES)} (got {self.side!r})")

    def met(self, x: float) -> bool:
        return bool(_SIDES[self.side](x, self.value))

    def margin(self, x: float) -> float:
        """The signed distance of ``x`` from the threshold, positive on the claim's side:
        x − value for ``>``/``>=``, value − x for ``<``/``<=`` (as :func:`margins`)."""
        return float(x - self.value if self.side in (">", ">=") else self.value - x)

    def __str__(self) -> str:
        return f"{self.side} {self.value:g}"

    @classmethod
    def parse(cls, text: str) -> "Threshold":
        m = re.fullmatch(r"\s*(>=|<=|>|<|≥|≤)\s*(-?[0-9.]+(?:e-?[0-9]+)?)\s*", text)
        if not m:
            raise ValueError(f"cannot read threshold {text!r} (write e.g. '> 0' or '>= 0.9')")
        side = {"≥": ">=", "≤": "<="}.get(m.group(1), m.group(1))
        return cls(side, float(m.group(2)))


@dataclass
class Evidence:
    """What decides a claim: ``fn(*samples)``, the statistic, over ``samples``, the per-run
    values of each stratum (an arm; one array each, one row per run). Values of one run that
    belong together (an arm's final steps and its late variation) go in one stratum as
    columns of a 2-D array, so that the bootstrap resamples them together. ``statistic``
    says it in words."""

    statistic: str
    samples: Tuple[np.ndarray, ...]
    fn: Callable[..., float]
    #: bootstrap resamples of the interval (None: :data:`N_RESAMPLES`); fewer for a statistic
    #: that refits models on every resample (table-6.1's classifiers)
    n_resamples: Optional[int] = None

    def __post_init__(self) -> None:
        self.samples = tuple(np.atleast_1d(np.asarray(s, dtype=float)) for s in self.samples)
        if not self.samples or any(len(s) == 0 for s in self.samples):
            raise ValueError("evidence needs at least one run in every stratum")
        if any(s.ndim > 2 for s in self.samples):
            raise ValueError("a stratum is a 1-D array (one value per run) or 2-D (one row per run)")

    def value(self) -> float:
        return float(self.fn(*self.samples))


@dataclass(frozen=True)
class Decision:
    value: float
    ci_low: float
    ci_high: float
    verdict: str
    #: for an inconclusive verdict, the seeds per arm that would decide it at the observed
    #: spread (None: decided, or the estimate sits on the threshold)
    seeds_needed: Optional[int] = None


def interval(evidence: Evidence, level: float = LEVEL, n_resamples: int = N_RESAMPLES,
             seed: int = 0) -> Tuple[float, float]:
    """The ``level`` percentile interval of the statistic, resampling each stratum's runs
    independently; the same numbers for the same ``seed``. A stratum of one run cannot be
    resampled: the interval is the point then."""
    from scipy import stats

    value = evidence.value()
    if min(len(s) for s in evidence.samples) < 2:
        return value, value

    # scipy resamples the runs' indices of each stratum independently; the statistic looks
    # the rows up, so that a run's values (the columns of a 2-D stratum) stay together
    data = evidence.samples
    runs = tuple(np.arange(len(s), dtype=float) for s in data)

    def statistic(*indices):
        return evidence.fn(*(s[np.asarray(i, dtype=int)] for s, i in zip(data, indices)))

    result = stats.bootstrap(runs, statistic, n_resamples=n_resamples, confidence_level=level,
                             method="percentile", paired=False, vectorized=False,
                             random_state=np.random.default_rng(seed))
    draws = np.asarray(result.bootstrap_distribution, dtype=float)
    draws = draws[~np.isnan(draws)]  # ±inf stays: an interval edge at infinity is still an edge
    if draws.size == 0:
        return value, value
    alpha = 100 * (1 - level) / 2
    low, high = (float(x) for x in np.percentile(draws, [alpha, 100 - alpha]))
    return min(low, value), max(high, value)


def decide(evidence: Evidence, threshold: Threshold, level: float = LEVEL, seed: int = 0) -> Decision:
    """The three-way verdict of ``evidence`` against ``threshold`` (module docstring)."""
    value = evidence.value()
    low, high = interval(evidence, level=level, n_resamples=evidence.n_resamples or N_RESAMPLES, seed=seed)
    if threshold.met(low) and threshold.met(high):
        return Decision(value, low, high, "holds")
    if not threshold.met(low) and not threshold.met(high):
        return Decision(value, low, high, "fails")
    n = min(len(s) for s in evidence.samples)
    gap = abs(value - threshold.value)
    # the interval's reach from the estimate towards the threshold (percentile intervals are
    # lopsided); the threshold lies inside it, so reach >= gap and the estimate is >= n
    reach = value - low if threshold.value < value else high - value
    needed = max(n + 1, math.ceil(n * (reach / gap) ** 2)) if gap > 0 else None
    return Decision(value, low, high, "inconclusive", needed)


def margins(*conditions: Tuple[float, str, float]) -> float:
    """The smallest signed margin of conditions ``(x, side, threshold)``: x − threshold for
    ``>``/``>=``, threshold − x for ``<``/``<=``; > 0 when every condition is met."""
    out = []
    for x, side, level in conditions:
        out.append(x - level if side in (">", ">=") else level - x)
    return float(min(out))


# --------------------------------------------------------------------------------------
# The thresholds, from the claim catalogue
# --------------------------------------------------------------------------------------
def thresholds(catalogue: Optional[Path] = None) -> Dict[str, Threshold]:
    """claim id → its threshold, read from the ``threshold`` column of CATALOGUE.md's claim
    tables (rows whose threshold is ``—`` have none yet: chapters not reproduced). Parsed
    once per version of the file."""
    from sbrl.report import CATALOGUE

    path = Path(catalogue or CATALOGUE)
    return dict(_parse_thresholds(path, path.stat().st_mtime_ns))


def threshold_value(claim_id: str) -> float:
    """The number in a claim's threshold (``>= 0.9`` → 0.9), for a module that also draws it."""
    return thresholds()[claim_id].value


@functools.lru_cache(maxsize=4)
def _parse_thresholds(path: Path, mtime_ns: int) -> Dict[str, Threshold]:
    text = path.read_text(encoding="utf-8")
    out: Dict[str, Threshold] = {}
    header: Sequence[str] = ()
    for line in text.splitlines():
        if not line.startswith("|"):
            header = ()
            continue
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
        if cells and cells[0] == "claim id":
            header = cells
            continue
        if header and "threshold" in header and cells and cells[0].startswith("C-"):
            raw = cells[header.index("threshold")].strip("` ")
            if raw and raw != "—":
                out[cells[0]] = Threshold.parse(raw)
    return out
