"""Every benchmark script starts: its imports resolve and its options parse (``--help``), so a
refactoring cannot leave a figure in the README that nobody can reproduce."""

from __future__ import annotations

import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest

from tests.serving import ROOT

pytestmark = pytest.mark.slow  # every script started in a subprocess: the full lane runs it
SCRIPTS = sorted((ROOT / "bench").glob("bench_*.py"))


def _help(script):
    return script, subprocess.run([sys.executable, str(script), "--help"], cwd=ROOT, capture_output=True, text=True, timeout=120)


def test_every_benchmark_script_imports_and_parses_its_options():
    assert len(SCRIPTS) >= 9
    with ThreadPoolExecutor(4) as pool:
        for script, run in pool.map(_help, SCRIPTS):
            assert run.returncode == 0, f"{script.name} --help failed:\n{run.stderr[-2000:]}"
            assert "usage:" in run.stdout, script.name
