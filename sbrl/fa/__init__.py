"""Function approximators: the relevance vector machine family (issue 2).

- :class:`RVM` — fast sequential marginal-likelihood RVM (Tipping & Faul 2003), with
  initial bases for the transfer step of Algorithm 2.
- :class:`FixedBasisRVM` — fRVM: given bases, only α, β, μ, Σ re-estimated (section 6.2.1).
- :class:`OnlineRVM` — oRVM / boRVM: one sample at a time, bounded memory (section 3.1).
- :class:`MultiOutputRVM` — moRVM: one model per output sharing β (section 3.1.2).

Every estimator follows scikit-learn conventions and snapshots to ``.npz`` without pickle:
``est.save_npz(path)`` / ``Class.load_npz(path)``, or :func:`save_npz` / :func:`load_npz`.
"""

from .multi import MultiOutputRVM
from .online import OnlineRVM
from .rvm import RVM, FixedBasisRVM

__all__ = ["RVM", "FixedBasisRVM", "OnlineRVM", "MultiOutputRVM", "save_npz", "load_npz"]

_CLASSES = {c.__name__: c for c in (RVM, FixedBasisRVM, OnlineRVM, MultiOutputRVM)}


def save_npz(estimator, path) -> None:
    """Write ``estimator`` (any sbrl.fa estimator with a ``save_npz`` method) to ``path``."""
    estimator.save_npz(path)


def _snapshot_class(name: str):
    """The class named in a snapshot's ``__class__`` entry: one of the RVMs above, or a
    class with a ``load_npz`` in another public ``sbrl.fa`` submodule (nn, gptd, svr, ...)."""
    if name in _CLASSES:
        return _CLASSES[name]
    import importlib
    import pkgutil

    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        cls = getattr(importlib.import_module(f"{__name__}.{info.name}"), name, None)
        if isinstance(cls, type) and hasattr(cls, "load_npz"):
            return cls
    return None


def load_npz(path):
    """Load any sbrl.fa estimator written by its ``save_npz``, whatever its class (the
    snapshot's ``__class__`` entry says which); arrays are read with ``allow_pickle=False``."""
    import numpy as np

    with np.load(path, allow_pickle=False) as data:
        if "__class__" not in data.files:
            raise ValueError(f"{path} is not an sbrl.fa snapshot (no __class__ entry)")
        name = str(data["__class__"])
    cls = _snapshot_class(name)
    if cls is None:
        raise ValueError(f"{path} holds an unknown estimator class {name!r}")
    return cls.load_npz(path)
