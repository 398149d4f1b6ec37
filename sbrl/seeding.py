"""One seed per run; every component draws from its own named stream of it.

``rng(seed, "data")`` and ``rng(seed, "exploration")`` are independent generators, and
each is the same for the same (seed, name): adding a new stream never shifts the numbers
an existing one produces, so results stay comparable as the code grows.
"""

from __future__ import annotations

import zlib

import numpy as np

#: The largest seed a job takes. numpy's SeedSequence (:func:`rng`) takes any non-negative
#: integer, however large (a negative one it refuses: "expected non-negative integer"); the
#: limit is the store's: a run's seed is a tag read back as a 64-bit integer (the report's
#: runs table), so the largest is 2**63 - 1.
MAX_SEED = 2**63 - 1


def rng(seed: int, stream: str) -> np.random.Generator:
    """The generator of the named ``stream`` of run ``seed``."""
    return np.random.default_rng([int(seed), zlib.crc32(stream.encode())])


def child_seed(seed: int, stream: str) -> int:
    """An integer seed for APIs that want one (``env.reset(seed=...)``), from the stream."""
    return int(rng(seed, stream).integers(2**31 - 1))
