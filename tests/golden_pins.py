"""Golden pins: numbers pinned in files under tests/, compared at a stated tolerance.

The last bits of a float depend on the CPU's vector units, the BLAS kernel and thread count and
the numpy / scipy / scikit-learn versions; a pin compares every float at ``atol + rtol * |want|``
and everything else (strings, integers, booleans, keys, lengths) exactly, so a different winner
among candidates still fails. ``pytest -m golden --remake-golden tests/core`` re-makes every pin.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

__all__ = ["SAMPLE_ATOL", "MODEL_RTOL", "assert_close", "check_pin"]

SAMPLE_ATOL = 1e-8  # sampled parameters (metres, seconds) and F's mean and std at them
MODEL_RTOL = 1e-6  # hyperparameters and data of a refitted F (an optimiser's stopping point moves with the library)


def assert_close(got: Any, want: Any, *, atol: float = 0.0, rtol: float = 0.0, where: str = "$") -> None:
    """AssertionError naming the JSON path of the first difference beyond the tolerance."""
    if isinstance(want, bool) or isinstance(got, bool) or isinstance(want, str) or want is None:
        assert got == want, f"{where}: {got!r} != {want!r}"
    elif isinstance(want, (int, float)) and isinstance(got, (int, float)):
        if isinstance(want, int) and isinstance(got, int):
            assert got == want, f"{where}: {got} != {want}"
        else:
            ok = math.isclose(got, want, rel_tol=rtol, abs_tol=atol) or (math.isnan(got) and math.isnan(want))
            assert ok, f"{where}: {got!r} != {want!r} beyond atol {atol:g}, rtol {rtol:g}"
    elif isinstance(want, dict):
        assert isinstance(got, dict) and sorted(got) == sorted(want), f"{where}: keys {sorted(got)} != {sorted(want)}"
        for key in want:
            assert_close(got[key], want[key], atol=atol, rtol=rtol, where=f"{where}.{key}")
    elif isinstance(want, (list, tuple)):
        assert isinstance(got, (list, tuple)) and len(got) == len(want), f"{where}: length {len(got)} != {len(want)}"
        for i, (g, w) in enumerate(zip(got, want)):
            assert_close(g, w, atol=atol, rtol=rtol, where=f"{where}[{i}]")
    else:
        assert got == want, f"{where}: {got!r} != {want!r}"


def check_pin(path: Path, got: Any, *, remake: bool, atol: float = 0.0, rtol: float = 0.0) -> None:
    """Compare ``got`` (JSON data) with the pin at ``path``, or write it there first when ``remake``."""
    if remake:
        path.write_text(json.dumps(got, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    assert_close(got, json.loads(path.read_text(encoding="utf-8")), atol=atol, rtol=rtol)
