"""Which stored runs a report renders: exactly the runs of the configs it describes.

A figure's MLflow experiment can hold runs of many configs: the figure's sweep under each
reading, runs a user made with an override (``fa.gamma=3.0``), runs of configs that an
edit of ``conf/`` has since changed, and the runs of studies (conf/study/). A report must
not mix them. So for each (arm, reading, seed) found in the store, :class:`Expected`
composes the config that the figure's experiment gives *today* at the report's profile
(``python -m sbrl experiment=<e> arm=<e>/<arm> reading=<r> seed=<k> profile=<p>`` would run
exactly it) and the report takes only the FINISHED run whose ``sbrl.config_hash`` is that
config's hash (the latest, if a job was forced to run again). Every other run is left out
and counted (:class:`LeftOut`): a run with other settings names the settings in which it
differs from today's config; a run whose arm or reading no longer composes is counted as a
config no longer composed; study runs, and runs on pilot seeds (:data:`PILOT_SEEDS_FROM`
and up), are rendered in the report's Studies section only.

A study's runs are selected by the same rule, with the study's own config
(``study=<name>`` and the swept values) in place of the experiment's
(:func:`sbrl.report.studies.render_study`).
"""

from __future__ import annotations

import functools
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import pandas as pd

from sbrl import tracking

#: Keys of a job's config that its params do not carry (every profile's counts) or that are
#: its identity rather than a setting.
_NOT_SETTINGS = ("scales", "force", "reading_changed")
#: How many differing settings one left-out line names per group of runs.
_SHOWN_KEYS = 3
#: Seeds from here on are pilot seeds: the studies choose settings on them, and no verdict
#: row ever uses one (the paper seeds, 0 to 9, and extra seeds below this decide verdicts).
PILOT_SEEDS_FROM = 100


@dataclass
class LeftOut:
    """The FINISHED job runs of a figure and profile that a report does not render.

    ``other_settings``: a description of the settings that differ from today's config
    (``fa.gamma=3.0``) → number of runs; ``gone``: runs whose arm or reading no longer
    composes; ``study``: runs of studies (rendered under Studies, never in a verdict)."""

    other_settings: Counter = field(default_factory=Counter)
    gone: int = 0
    study: int = 0
    pilot: int = 0  # runs of the experiment's own configs on pilot seeds (a study's baselines)

    @property
    def total(self) -> int:
        return sum(self.other_settings.values()) + self.gone + self.study + self.pilot

    def __bool__(self) -> bool:
        return self.total > 0

    def text(self) -> str:
        """``left out: 2 runs with other settings (fa.gamma=3.0); 4 runs of configs no longer
        composed``; "" when nothing was left out."""
        parts = []
        n_other = sum(self.other_settings.values())
        if n_other:
            which = "; ".join(f"{desc}: {n}" if len(self.other_settings) > 1 else desc
                              for desc, n in self.other_settings.most_common())
            parts.append(f"{_runs(n_other)} with other settings ({which})")
        if self.gone:
            parts.append(f"{_runs(self.gone)} of configs no longer composed")
        if self.study:
            parts.append(f"{_runs(self.study)} of studies (rendered under Studies only)")
        if self.pilot:
            parts.append(f"{_runs(self.pilot)} on pilot seeds ({PILOT_SEEDS_FROM} and up: studies' baselines, "
                         "never a verdict's)")
        return "left out: " + "; ".join(parts) if parts else ""


def _runs(n: int) -> str:
    return f"{n} run" + ("" if n == 1 else "s")


def settings_of(cfg) -> Dict[str, str]:
    """A composed job config as the flat ``key → text`` params its run logs
    (:meth:`sbrl.tracking.JobRun._log_config`), without the keys that are not settings."""
    data = tracking.job_config(cfg)
    for key in _NOT_SETTINGS:
        data.pop(key, None)
    return {k: v[:6000] for k, v in tracking.flatten(data).items()}


def differing_settings(row: pd.Series, expected: Dict[str, str]) -> str:
    """``fa.gamma=3.0`` (up to three keys, sorted, ``…`` for more): the logged params of a run
    that differ from the expected config's; ``settings not in its params`` when none does
    (a change of a key the params do not show, e.g. a per-profile count)."""
    keys = sorted(key for key, value in expected.items()
                  if f"params.{key}" in row.index and pd.notna(row[f"params.{key}"])
                  and str(row[f"params.{key}"]) != value)
    missing = sorted(key for key in expected if f"params.{key}" not in row.index or pd.isna(row[f"params.{key}"]))
    shown = [f"{key}={row[f'params.{key}']}" for key in keys[:_SHOWN_KEYS]]
    if len(keys) > _SHOWN_KEYS:
        shown.append("…")
    if not shown and missing:
        shown = [f"without {', '.join(missing[:_SHOWN_KEYS])}" + (" …" if len(missing) > _SHOWN_KEYS else "")]
    return ", ".join(shown) or "settings not in its params"


@functools.lru_cache(maxsize=1024)
def _composed(overrides: Tuple[str, ...]):
    """:func:`sbrl.app.compose_job` of these overrides, composed once per process (Hydra takes
    about half a second a config; a report, or a test session rendering many, asks for the
    same ones again). The config tree is read when first asked: a process that edits conf/
    must call ``_composed.cache_clear()``. Callers set the seed before they hash."""
    from sbrl.app import compose_job

    return compose_job(list(overrides))


class Expected:
    """Today's config of each (arm, reading, seed) of one experiment at one profile: composed
    once per (arm, reading) (:func:`sbrl.app.compose_job`), the seed set per run.

    ``extra``: overrides every job has (a study's ``study=<name>`` and swept values).
    ``arm_option``: maps a logged arm name to its ``conf/arm/<experiment>/`` option where
    they differ (fig-6.5's ``random_g0.1``)."""

    def __init__(self, experiment: str, profile: str, extra: Sequence[str] = (),
                 arm_option: Optional[Callable[[str], str]] = None):
        self.experiment, self.profile, self.extra = experiment, profile, list(extra)
        self.arm_option = arm_option or (lambda arm: arm)
        self._composed: Dict[Tuple[str, str], object] = {}

    def config(self, arm: str, reading: str, seed: int):
        """The composed config, or None if the arm or reading no longer composes."""
        from sbrl.app import ConfigError

        key = (arm, reading)
        if key not in self._composed:
            try:
                option = self.arm_option(arm)
                self._composed[key] = _composed((f"experiment={self.experiment}", f"arm={self.experiment}/{option}",
                                                 f"reading={reading}", f"profile={self.profile}", *self.extra))
            except (ConfigError, LookupError, ValueError):
                self._composed[key] = None
        cfg = self._composed[key]
        if cfg is None:
            return None
        cfg.seed = int(seed)
        return cfg


def select(frame: pd.DataFrame, expected: Expected, left_out: LeftOut) -> pd.DataFrame:
    """The rows of ``frame`` (job runs: columns arm, reading, seed, start_time, the config
    hash tag and params) that are runs of today's configs, one per (arm, reading, seed): the
    latest. The others are counted in ``left_out``."""
    hash_column = f"tags.{tracking.TAG_CONFIG_HASH}"
    keep: List[bool] = []
    for _, row in frame.iterrows():
        cfg = expected.config(str(row["arm"]), str(row["reading"]), int(row["seed"]))
        if cfg is None:
            left_out.gone += 1
            keep.append(False)
        elif row.get(hash_column) == tracking.config_hash(cfg):
            keep.append(True)
        else:
            left_out.other_settings[differing_settings(row, settings_of(cfg))] += 1
            keep.append(False)
    kept = frame[pd.Series(keep, index=frame.index, dtype=bool)] if len(frame) else frame
    return (kept.sort_values("start_time").drop_duplicates(subset=["arm", "seed", "reading"], keep="last")
            .sort_values(["arm", "seed"]).reset_index(drop=True))


def source_config(cfg):
    """Today's config of the job whose trained agent a figure with a ``source`` reads: the
    source experiment's, same arm, seed, reading and profile (None if it no longer composes).
    Its env is the one the agent learned in (a reading may move it: ``arm_centred``)."""
    from sbrl.report import _experiment_specs

    experiment = _experiment_specs()[str(cfg.source)][0]
    return Expected(experiment, str(cfg.profile)).config(str(cfg.arm), str(cfg.reading), int(cfg.seed))


def source_run(cfg):
    """The run a figure that analyses another's trained agents reads (fig-4.4 reads
    fig-4.3's, fig-5.6 fig-5.5's): the source figure's FINISHED run of today's config for this
    job's arm, seed, reading and profile (the latest, if it was forced again), never a run
    of other settings or of a study. Raises LookupError naming the command that makes it."""
    expected = source_config(cfg)
    found = None if expected is None else tracking.find_job_run(
        str(cfg.source), str(cfg.arm), int(cfg.seed), str(cfg.profile), str(cfg.reading),
        config_hash=tracking.config_hash(expected))
    if found is None:
        raise LookupError(f"{cfg.figure} analyses {cfg.source}'s trained agents, but {cfg.source} has no "
                          f"FINISHED {cfg.profile} run of today's config of arm {cfg.arm!r}, seed {cfg.seed}: run "
                          f"`make reproduce-{cfg.source}` first")
    return found
