"""A throwaway PostgreSQL server for tests: initdb into a temporary folder, a Unix socket only
(no TCP), stopped and removed afterwards. Runs the server as the ``postgres`` user when the tests
run as root (PostgreSQL refuses root)."""

from __future__ import annotations

import contextlib
import os
import pwd
import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path


def _bin(name: str) -> str | None:
    for folder in sorted(Path("/usr/lib/postgresql").glob("*/bin"), reverse=True):
        if (folder / name).exists():
            return str(folder / name)
    return shutil.which(name)


def available() -> str | None:
    """Why a server cannot be started here, or None when it can."""
    if _bin("initdb") is None or _bin("pg_ctl") is None:
        return "PostgreSQL server binaries (initdb, pg_ctl) not installed"
    try:
        import psycopg  # noqa: F401
    except ImportError:
        return "psycopg not installed"
    if os.geteuid() == 0:
        try:
            pwd.getpwnam("postgres")
        except KeyError:
            return "running as root and there is no postgres user to run the server as"
    return None


@contextlib.contextmanager
def postgres_server() -> Iterator[str]:
    """Start a server; yields a SQLAlchemy URL for database ``execplain``."""
    folder = Path(tempfile.mkdtemp(prefix="execplain-pg-"))
    data, sock = folder / "data", folder / "sock"
    sock.mkdir()
    as_root = os.geteuid() == 0
    if as_root:
        uid, gid = pwd.getpwnam("postgres").pw_uid, pwd.getpwnam("postgres").pw_gid
        for p in (folder, sock):
            os.chown(p, uid, gid)

    def run(*cmd: str) -> None:
        full = (["runuser", "-u", "postgres", "--"] if as_root else []) + list(cmd)
        subprocess.run(full, check=True, capture_output=True, timeout=120)

    port = "5433"
    try:
        run(_bin("initdb"), "-D", str(data), "-U", "postgres", "--auth=trust", "-E", "UTF8", "--no-instructions")  # type: ignore[arg-type]
        run(
            _bin("pg_ctl"),
            "-D",
            str(data),
            "-w",
            "-l",
            str(folder / "log"),
            "-o",  # type: ignore[arg-type]
            f"-k {sock} -p {port} -c listen_addresses='' -c fsync=off",
            "start",
        )
        run(_bin("createdb") or "createdb", "-h", str(sock), "-p", port, "-U", "postgres", "execplain")
        yield f"postgresql+psycopg://postgres@/execplain?host={sock}&port={port}"
    finally:
        with contextlib.suppress(Exception):
            run(_bin("pg_ctl"), "-D", str(data), "-m", "immediate", "stop")  # type: ignore[arg-type]
        shutil.rmtree(folder, ignore_errors=True)
