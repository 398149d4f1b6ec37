"""Optimisers written for sbrl (scipy has no scaled conjugate gradient)."""

from sbrl.optim.scg import SCGResult, scg

__all__ = ["SCGResult", "scg"]
