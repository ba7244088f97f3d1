"""Discrete choices that do not hang on the last bits of a float.

Which training points are nearest, which candidate wins: a choice made on raw float64 values can
flip between CPUs, BLAS kernels or library versions where two values are mathematically equal
(training points on a grid of constraints, symmetric candidates) and differ only in rounding. The
choices round their keys to ``DECISION_RESOLUTION`` first and break ties by index (a stable sort,
the first maximum), so such ties resolve alike everywhere.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DECISION_RESOLUTION", "SCORE_RESOLUTION", "decision_keys", "stable_order", "first_best"]

DECISION_RESOLUTION = 1e-9  # far below any distance (m, s) or success probability a choice means to tell apart
# guided's scores are success probabilities screened in float32 (about 6e-8 apart near 1): scores
# within 1e-6 of each other are a tie, which the first candidate of its group wins
SCORE_RESOLUTION = 1e-6


def decision_keys(values: np.ndarray, resolution: float = DECISION_RESOLUTION) -> np.ndarray:
    """``values`` rounded to multiples of ``resolution`` (infinities kept), the keys choices compare."""
    with np.errstate(invalid="ignore", over="ignore"):
        keys = np.round(np.asarray(values, dtype=np.float64) / resolution)
    return np.where(np.isfinite(values), keys, values)


def stable_order(values: np.ndarray) -> np.ndarray:
    """Indices that sort ``values`` ascending by their decision keys, ties in index order."""
    return np.argsort(decision_keys(values), kind="stable")


def first_best(scores: np.ndarray, groups: int, size: int, resolution: float = DECISION_RESOLUTION) -> np.ndarray:
    """Per group of ``size`` consecutive scores, the index within the group of the highest decision
    key (the first of equals)."""
    return np.argmax(decision_keys(scores, resolution).reshape(groups, size), axis=1)
