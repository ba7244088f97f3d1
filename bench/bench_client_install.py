"""The light route, measured: a fresh virtual environment with only ``pip install <repo>`` (the
base install: the REST client), its size on disk, what ``import execplain.client`` loads and how
long it takes (median of repeated fresh interpreters).

    python bench/bench_client_install.py [--repeat 20]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("numpy", "scipy", "sklearn", "clingo", "pybullet", "fastapi", "sqlalchemy", "pydantic", "uvicorn", "orjson")


def size_mb(path: Path) -> float:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file() and not f.is_symlink()) / 2**20


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        venv = Path(tmp) / "venv"
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        python = str(venv / "bin" / "python")
        start = time.perf_counter()
        subprocess.run([python, "-m", "pip", "install", "-q", str(ROOT)], check=True, stderr=subprocess.DEVNULL)
        install_s = time.perf_counter() - start
        bare = Path(tmp) / "bare"
        subprocess.run([sys.executable, "-m", "venv", str(bare)], check=True)
        probe = f"import sys, execplain.client; print(' '.join(sorted({{m.split('.')[0] for m in sys.modules}} & {set(HEAVY)!r})))"
        loaded = subprocess.run([python, "-c", probe], cwd="/", capture_output=True, text=True, check=True).stdout.split()
        times = []
        for _ in range(args.repeat):
            t = time.perf_counter()
            subprocess.run([python, "-c", "import execplain.client"], cwd="/", check=True)
            times.append(time.perf_counter() - t)
        empty = []
        for _ in range(args.repeat):
            t = time.perf_counter()
            subprocess.run([python, "-c", "pass"], cwd="/", check=True)
            empty.append(time.perf_counter() - t)
        print(f"load {os.getloadavg()[0]:.1f}")
        print(f"install (pip install <repo>, warm cache): {install_s:.1f} s")
        print(f"venv size: {size_mb(venv):.0f} MB (an empty venv: {size_mb(bare):.0f} MB)")
        print(f"heavy modules loaded by import execplain.client: {loaded or 'none'}")
        print(
            f"python -c 'import execplain.client': {statistics.median(times) * 1e3:.0f} ms median (an empty interpreter: {statistics.median(empty) * 1e3:.0f} ms), {args.repeat} runs"
        )


if __name__ == "__main__":
    main()
