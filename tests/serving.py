"""A real ``execplain serve`` for end-to-end and browser tests: a free loopback port, a SQLite
file, the server's log, started and stopped around a ``with`` block."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]

__all__ = ["ROOT", "free_port", "running_server"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


FLOATING_SEED = ROOT / "service" / "seed_data" / "floating"


@contextmanager
def running_server(db: Path, log: Path, port: int | None = None, args: tuple[str, ...] = (), **env: str) -> Iterator[str]:
    """``execplain serve`` over the SQLite file ``db`` (its folder the working directory) on
    ``port`` (default: a free one), with the extra command-line ``args`` (e.g. ``("--workers", "2")``),
    output appended to ``log``; yields the base URL once /health answers. The API key is off
    unless ``env`` sets EXECPLAIN_API_KEY; the seed data are the floating world's (the numbers
    the tests' contexts and grasps are) unless ``env`` sets EXECPLAIN_SEED_DIR."""
    port = free_port() if port is None else port
    environ = dict(os.environ, EXECPLAIN_DATABASE_URL=f"sqlite:///{db}", PYTHONPATH=str(ROOT), EXECPLAIN_SEED_DIR=str(FLOATING_SEED), **env)
    if "EXECPLAIN_API_KEY" not in env:
        environ.pop("EXECPLAIN_API_KEY", None)
    with open(log, "a") as out:
        proc = subprocess.Popen(
            [sys.executable, "-m", "execplain.service.cli", "serve", "--port", str(port), *args],
            cwd=db.parent,
            env=environ,
            stdout=out,
            stderr=subprocess.STDOUT,
        )
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                if httpx.get(f"{url}/health", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"server did not start:\n{log.read_text()}")
            time.sleep(0.1)
        yield url
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
