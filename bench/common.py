"""Helpers the seed-sweeping benchmarks share: seed lists from the command line, median [range]
cells, and the results files the documentation's tables are rendered from."""

from __future__ import annotations

import datetime
import json
import os
import statistics
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any


def seeds_of(text: str) -> list[int]:
    """``0-4`` (a range, both ends included) or ``0,3,7``."""
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def spread(values: Sequence[float], fmt: str = "g") -> str:
    """``median [min-max]`` of ``values``."""
    return f"{statistics.median(values):{fmt}} [{min(values):{fmt}}-{max(values):{fmt}}]"


def write_results(path: str | Path, kind: str, runs: list[dict[str, Any]], **options: Any) -> None:
    """A results file: what ran (the command, its options, the date, the load) and every run's figures."""
    doc = {
        "kind": kind,
        "command": "python " + " ".join(sys.argv),
        "date": datetime.date.today().isoformat(),
        "load": [round(x, 1) for x in os.getloadavg()],
        "options": options,
        "runs": runs,
    }
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n", encoding="utf-8")
