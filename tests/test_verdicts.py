"""Verdicts with their uncertainty (sbrl.report.verdicts): the interval over seeds and the
three-way verdict on synthetic runs whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest

from sbrl.report import Claim, claim_row
from sbrl.report.verdicts import Evidence, Threshold, decide, interval, margins, thresholds


def runs(mean: float, n: int = 10, spread: float = 1.0, seed: int = 0) -> np.ndarray:
    return mean + spread * np.random.default_rng(seed).standard_normal(n)


def difference(a, b):
    return float(a.mean() - b.mean())


def test_a_clear_win_holds_a_clear_loss_fails_a_tie_is_inconclusive():
    above = Threshold(">", 0.0)
    win = decide(Evidence("a - b", (runs(5.0, seed=1), runs(0.0, seed=2)), difference), above)
    loss = decide(Evidence("a - b", (runs(0.0, seed=3), runs(5.0, seed=4)), difference), above)
    tie = decide(Evidence("a - b", (runs(0.0, seed=5), runs(0.0, seed=5) + 1e-3), difference), above)
    assert win.verdict == "holds" and win.ci_low > 0
    assert loss.verdict == "fails" and loss.ci_high < 0
    assert tie.verdict == "inconclusive" and tie.ci_low < 0 < tie.ci_high
    for d in (win, loss, tie):
        assert d.ci_low <= d.value <= d.ci_high


def test_the_interval_is_the_bootstrap_percentile_interval_of_the_mean():
    # one stratum, statistic = mean: the 95% interval is close to mean ± 1.96 σ/√n
    x = runs(2.0, n=200, spread=1.0, seed=7)
    low, high = interval(Evidence("mean", (x,), lambda a: float(a.mean())))
    se = x.std(ddof=1) / np.sqrt(len(x))
    assert low == pytest.approx(x.mean() - 1.96 * se, abs=0.3 * se)
    assert high == pytest.approx(x.mean() + 1.96 * se, abs=0.3 * se)


def test_same_runs_same_numbers():
    e = Evidence("a - b", (runs(1.0, seed=1), runs(0.5, seed=2)), difference)
    assert decide(e, Threshold(">", 0)) == decide(e, Threshold(">", 0))


def test_an_inconclusive_verdict_says_how_many_seeds_would_decide_it():
    # a true difference of 0.5 with unit spread: 10 seeds straddle 0, the estimate asks for more
    e = Evidence("a - b", (runs(0.5, seed=11), runs(0.0, seed=12)), difference)
    d = decide(e, Threshold(">", 0))
    assert d.verdict == "inconclusive" and d.seeds_needed > 10
    # with that many seeds drawn from the same arms the interval clears the threshold
    n = d.seeds_needed * 2
    assert decide(Evidence("a - b", (runs(0.5, n, seed=13), runs(0.0, n, seed=14)), difference),
                  Threshold(">", 0)).verdict == "holds"


def test_runs_without_spread_give_a_point_interval():
    d = decide(Evidence("share", (np.ones(10),), lambda a: float(a.mean())), Threshold(">=", 0.9))
    assert (d.value, d.ci_low, d.ci_high, d.verdict) == (1.0, 1.0, 1.0, "holds")


def test_margins_are_positive_only_when_every_condition_holds():
    assert margins((0.5, "<", 0.9), (0.95, ">=", 0.9)) == pytest.approx(0.05)
    assert margins((0.95, "<", 0.9), (0.95, ">=", 0.9)) == pytest.approx(-0.05)


@pytest.mark.parametrize("text, side, value", [("> 0", ">", 0.0), (">= 0.9", ">=", 0.9), ("≤ -2", "<=", -2.0),
                                               ("`< 1e-3`".strip("`"), "<", 1e-3)])
def test_threshold_parse(text, side, value):
    assert Threshold.parse(text) == Threshold(side, value)
    with pytest.raises(ValueError):
        Threshold.parse("near one")


def test_every_claim_of_every_module_has_a_threshold_in_the_catalogue():
    from test_catalogue import _module_claims

    limits = thresholds()
    missing = [c for claims in _module_claims().values() for c in claims if c not in limits]
    assert not missing, f"claims without a threshold in CATALOGUE.md: {missing}"


def test_a_claim_row_carries_its_statistic_interval_and_verdict():
    limits = {"C-9.9-x": Threshold(">", 0.0)}
    claim = Claim("C-9.9-x", "a beats b", "a 5, b 0",
                  evidence=Evidence("mean of a minus mean of b", (runs(5.0), runs(0.0, seed=1)), difference))
    row = claim_row(claim, limits)
    assert row["verdict"] == "holds" and row["holds"] is True and row["threshold"] == "> 0"
    assert row["ci_low"] < row["value"] < row["ci_high"]
    assert claim_row(Claim("C-9.9-x", "a beats b", "needs arm b"), limits)["verdict"] == "undecided"
    with pytest.raises(ValueError):  # a verdict without evidence
        claim_row(Claim("C-9.9-x", "a beats b", "a 5", holds=True), limits)


def test_a_runs_values_in_one_stratum_are_resampled_together():
    # columns of one run move together: x - y is 0 in every run, so in every resample
    x = runs(3.0, seed=21)
    paired = Evidence("mean(x - y)", (np.column_stack([x, x]),), lambda s: float((s[:, 0] - s[:, 1]).mean()))
    assert interval(paired) == (0.0, 0.0)
    apart = Evidence("mean x - mean y", (x, x.copy()), difference)  # separate strata: resampled apart
    low, high = interval(apart)
    assert low < 0 < high
