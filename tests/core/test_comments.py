"""Comments say why; figures of time live in benchmark output and docs/results, where they are dated."""

from __future__ import annotations

import io
import re
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FOLDERS = ("rules", "reasoning", "sim", "service", "bench")
TIMING = re.compile(r"\d\s?(ms|us|µs)\b|~\d[\d.,]*\s?s\b")  # "~16 ms", "10 us", "~0.3 s" (not "1.5 s (t_tau)")


def _timed_comments(path: Path) -> list[str]:
    tokens = tokenize.generate_tokens(io.StringIO(path.read_text(encoding="utf-8")).readline)
    return [f"{path.relative_to(ROOT)}:{t.start[0]}: {t.string}" for t in tokens if t.type == tokenize.COMMENT and TIMING.search(t.string)]


def test_no_comment_quotes_a_time_measurement() -> None:
    found = [
        c for folder in FOLDERS for p in sorted((ROOT / folder).rglob("*.py")) if "interfaces" not in p.parts for c in _timed_comments(p)
    ]
    assert not found, "\n".join(found)


def test_the_timing_pattern_tells_a_measurement_from_a_duration() -> None:
    assert TIMING.search("# deferred: rdflib (~60 ms) loads") and TIMING.search("# 10 us on scalars")
    assert not TIMING.search("# m/s: 0.15 m (d_tau) takes 1.5 s (t_tau)")
