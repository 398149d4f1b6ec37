"""Comparing two code paths that compute one formula: to a stated bound, never "bit for bit".

Bit identity is a property of one code path (the same code, config and seed on one machine
give the same bits: tests/test_rvm.py's cross-process test, the harness's re-run tests).
Between two code paths it is a property of the CPU: the compiled steps call libm's ``exp``
through numba, numpy calls its own SIMD loops where the CPU has them, and on an AVX-512
machine the two differ by one ulp on about 5% of inputs (on AVX2 machines they agree). So a
test of two paths states how far apart they may be, and why:

- :data:`EXP_ULP`: one kernel value, two ``exp`` implementations. Each is within about
  1–2.5 ulp of the true value (numpy documents its AVX-512 exp to < 2.52 ulp), so they are
  within 4 ulp of each other.
- :func:`assert_sum_close`: a sum (a dot product, a kernel expansion) of terms that differ by
  a few ulp, or summed in another order, differs by at most n · ε · Σ|terms| (the textbook
  bound of floating-point summation, Higham, Accuracy and Stability, eq. 4.3).
- :func:`nudged`: a matrix with about 5% of its entries moved by one ulp, deterministically
  (the same input gives the same nudge, as a real ``exp`` would), so that a test checks its
  bound on this machine as on one whose ``exp`` differs: the 1-ulp disagreement of the
  AVX-512 machine, made here.
"""

from __future__ import annotations

import numpy as np

#: ulp between two implementations of exp(x) (libm's through numba; numpy's SIMD loops).
EXP_ULP = 4
EPS = np.finfo(float).eps


def assert_ulp(actual, desired, maxulp: int, what: str = "") -> None:
    """Every entry within ``maxulp`` units in the last place (``np.testing.assert_array_max_ulp``);
    ``what`` names the quantity in the failure message."""
    actual, desired = np.asarray(actual, dtype=float), np.asarray(desired, dtype=float)
    assert actual.shape == desired.shape, (what, actual.shape, desired.shape)
    try:
        np.testing.assert_array_max_ulp(actual, desired, maxulp=maxulp)
    except AssertionError as err:
        raise AssertionError(f"{what}: {err}") from None


def assert_sum_close(actual, desired, magnitude, n_ulp: float, what: str = "") -> None:
    """|actual − desired| ≤ n_ulp · ε · magnitude, entry by entry, where ``magnitude`` is the
    sum of the absolute values of the terms (Σ|w_i k_i|): the bound of two summations of
    terms that each differ by a few ulp."""
    actual, desired, magnitude = (np.asarray(a, dtype=float) for a in (actual, desired, magnitude))
    excess = np.abs(actual - desired) - n_ulp * EPS * magnitude
    assert excess.max(initial=-1.0) <= 0.0, (
        f"{what}: differs by more than {n_ulp} ulp of the sum of |terms| "
        f"(largest excess {excess.max():.3g}, at {np.unravel_index(excess.argmax(), excess.shape)})")


def nudged(values: np.ndarray, share: int = 20) -> np.ndarray:
    """A copy of ``values`` with about one entry in ``share`` moved one ulp up or down, chosen
    by the entry's own bits (so equal inputs get equal outputs, as from an ``exp`` that rounds
    differently); exact 0 and 1 (a kernel's diagonal) stay."""
    values = np.array(values, dtype=float)
    bits = values.view(np.uint64)
    mix = (bits * np.uint64(0x9E3779B97F4A7C15)) >> np.uint64(40)  # a multiplicative hash of the bits
    move = (mix % np.uint64(share) == 0) & (values != 0.0) & (values != 1.0)
    up = (mix // np.uint64(share)) % np.uint64(2) == 0
    values[move & up] = np.nextafter(values[move & up], np.inf)
    values[move & ~up] = np.nextafter(values[move & ~up], -np.inf)
    return values
