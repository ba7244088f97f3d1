"""Helpers the seed-sweeping benchmarks share: seed lists from the command line and median [range] cells."""

from __future__ import annotations

import statistics
from collections.abc import Sequence


def seeds_of(text: str) -> list[int]:
    """``0-4`` (a range, both ends included) or ``0,3,7``."""
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def spread(values: Sequence[float], fmt: str = "g") -> str:
    """``median [min-max]`` of ``values``."""
    return f"{statistics.median(values):{fmt}} [{min(values):{fmt}}-{max(values):{fmt}}]"
