"""Jobs belong to the process running them: a server starting on the same database fails only the
jobs whose process is gone, and a server that cannot get its port touches nothing."""

from __future__ import annotations

import os
import socket
import subprocess
import sys

import httpx
import pytest

from execplain.service.jobs import JobManager
from execplain.service.store import crud
from execplain.service.store.db import Database
from execplain.service.store.liveness import process_started
from execplain.service.store.tables import JobOwnerRow, JobRow
from tests.serving import ROOT, free_port, running_server

pytestmark = pytest.mark.slow  # real servers: the full lane runs these (docs/contributing.md)


def _open_job(db: Database, job_id: str, owner: tuple[str, int, str] | None) -> None:
    with db.write() as session:
        crud.add_job(session, job_id, "experiment", {"scenario": "pull_cup"})
        crud.update_job(session, job_id, status="running", progress=0.3)
        if owner is not None:
            session.add(JobOwnerRow(job_id=job_id, host=owner[0], pid=owner[1], started=owner[2]))


def _status(db: Database, job_id: str) -> tuple[str, str | None]:
    with db.session() as session:
        row = session.get(JobRow, job_id)
        return row.status, row.error


def test_only_jobs_whose_process_is_gone_are_failed(tmp_path):
    db = Database(f"sqlite:///{tmp_path / 'j.db'}")
    db.create_all()
    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True, check=True)
    dead_pid = int(done.stdout)
    me = (socket.gethostname(), os.getpid(), process_started(os.getpid()))
    assert me[2] is not None and process_started(dead_pid) is None
    _open_job(db, "alive", me)
    _open_job(db, "dead", (me[0], dead_pid, "12345"))
    _open_job(db, "reused-pid", (me[0], os.getpid(), "1"))  # this pid, but another process's start time
    _open_job(db, "legacy", None)  # a job from before owners were recorded
    _open_job(db, "elsewhere", ("another-host.example", 1, "1"))
    assert JobManager(db).fail_interrupted() == 3
    assert _status(db, "alive") == ("running", None) and _status(db, "elsewhere") == ("running", None)
    for job in ("dead", "reused-pid", "legacy"):
        status, error = _status(db, job)
        assert status == "failed" and "stopped" in error
    assert JobManager(db).fail_interrupted() == 0  # nothing left to fail; finished jobs are never touched
    db.dispose()


def test_a_second_server_neither_steals_the_port_nor_fails_the_first_one_s_jobs(tmp_path):
    db_path, port = tmp_path / "execplain.db", free_port()
    with running_server(db_path, tmp_path / "a.log", port) as url:
        assert httpx.get(f"{url}/health").status_code == 200
        server_pid = _server_pid(port)
        db = Database(f"sqlite:///{db_path}")
        _open_job(db, "busy", (socket.gethostname(), server_pid, process_started(server_pid)))
        env = dict(os.environ, EXECPLAIN_DATABASE_URL=f"sqlite:///{db_path}", PYTHONPATH=str(ROOT))
        same_port = subprocess.run(
            [sys.executable, "-m", "execplain.service.cli", "serve", "--port", str(port)],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert same_port.returncode == 2 and "--port" in same_port.stderr and "cannot listen" in same_port.stderr
        assert _status(db, "busy") == ("running", None)
        with running_server(db_path, tmp_path / "b.log"):  # another port, the same database: starts, leaves the job alone
            assert _status(db, "busy") == ("running", None)
        db.dispose()


def _server_pid(port: int) -> int:
    """The pid of the process listening on ``port`` (from /proc/net/tcp and the fds)."""
    inodes = set()
    with open("/proc/net/tcp") as fh:
        for line in fh.readlines()[1:]:
            fields = line.split()
            if int(fields[1].split(":")[1], 16) == port and fields[3] == "0A":  # LISTEN
                inodes.add(fields[9])
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
                if target.startswith("socket:[") and target[8:-1] in inodes:
                    return int(pid)
        except OSError:
            continue
    raise AssertionError(f"nothing listens on {port}")
