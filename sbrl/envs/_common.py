"""Small helpers shared by the environments (argument checking, start states)."""

from __future__ import annotations

from typing import Any

import numpy as np


def as_state(value: Any, low: np.ndarray, high: np.ndarray, name: str) -> np.ndarray:
    """``value`` as a float64 state vector inside the closed box [low, high].

    Raises ValueError with a one-line message naming ``name`` otherwise.
    """
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a sequence of {len(low)} numbers, got {value!r}") from None
    if arr.shape != low.shape:
        raise ValueError(f"{name} must have {len(low)} values, got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if np.any(arr < low) or np.any(arr > high):
        raise ValueError(
            f"{name} must lie in [{list(low)}, {list(high)}], got {list(arr)}"
        )
    return arr


def option(options: dict | None, key: str, default: Any = None) -> Any:
    """``options[key]`` if present (and not None), else ``default``."""
    if options is None:
        return default
    if not isinstance(options, dict):
        raise ValueError(f"options must be a dict or None, got {type(options).__name__}")
    value = options.get(key)
    return default if value is None else value
