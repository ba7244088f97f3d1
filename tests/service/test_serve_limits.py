"""A real ``execplain serve``: the body read timeout, learns queued across two worker processes,
and the consent that open writes on a reachable host need."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import pytest

from execplain.service.commands.serve import is_loopback
from tests.serving import ROOT, free_port, running_server

pytestmark = pytest.mark.slow  # real servers: the full lane runs these (docs/contributing.md)


def _serve(tmp_path: Path, *args: str, **env: str) -> subprocess.CompletedProcess[str]:
    environ = dict(os.environ, EXECPLAIN_DATABASE_URL=f"sqlite:///{tmp_path / 'db.sqlite'}", PYTHONPATH=str(ROOT), **env)
    if "EXECPLAIN_API_KEY" not in env:
        environ.pop("EXECPLAIN_API_KEY", None)
    return subprocess.run(
        [sys.executable, "-m", "execplain.service.cli", "serve", "--port", str(free_port()), *args],
        cwd=tmp_path,
        env=environ,
        capture_output=True,
        text=True,
        timeout=60,
    )


def test_a_stalled_body_is_answered_408_and_the_connection_closed(tmp_path):
    with running_server(tmp_path / "db.sqlite", tmp_path / "log", EXECPLAIN_BODY_TIMEOUT_S="0.5", EXECPLAIN_SEED_ON_START="false") as url:
        port = int(url.rsplit(":", 1)[1])
        with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
            s.sendall(
                b'POST /v1/experiences HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{"experien'
            )  # 10 of 100 bytes, then nothing
            t = time.monotonic()
            data = b""
            while chunk := s.recv(65536):  # the server closes: recv ends
                data += chunk
            waited = time.monotonic() - t
        head, _, body = data.partition(b"\r\n\r\n")
        assert head.startswith(b"HTTP/1.1 408") and b"connection: close" in head.lower()
        assert b'"field":"body"' in body and b"EXECPLAIN_BODY_TIMEOUT_S" in body
        assert 0.4 < waited < 5
        assert httpx.get(f"{url}/health", timeout=5).status_code == 200  # the server goes on serving


def test_concurrent_learns_queue_across_two_workers(tmp_path):
    env = {"EXECPLAIN_MAX_WAITING_LEARNS": "2"}
    db, log = tmp_path / "db.sqlite", tmp_path / "log"
    environ_workers = {"EXECPLAIN_LOG_LEVEL": "warning", **env}
    with running_server(db, log, args=("--workers", "2"), **environ_workers) as url:

        def learn(_: int) -> int:
            return httpx.post(f"{url}/v1/models", json={"action": "pull", "object": "cup"}, timeout=120).status_code

        with ThreadPoolExecutor(8) as pool:
            codes = list(pool.map(learn, range(8)))
        assert codes.count(201) >= 3 and set(codes) <= {201, 409}  # one runs, two wait, in whichever worker; the rest 409
        assert codes.count(409) >= 1
        versions = [m["version"] for m in httpx.get(f"{url}/v1/models", params={"object": "cup"}, timeout=10).json()["models"]]
        assert versions == list(range(1, len(versions) + 1)) and len(versions) == 1 + codes.count(201)


def test_a_reachable_host_without_a_key_needs_consent(tmp_path):
    r = _serve(tmp_path, "--host", "0.0.0.0")
    assert r.returncode == 2 and "--host" in r.stderr and "--allow-open-writes" in r.stderr and "EXECPLAIN_API_KEY" in r.stderr
    assert not (tmp_path / "db.sqlite").exists()  # refused before touching the database


def test_open_writes_with_consent_or_a_key_start(tmp_path):
    for args, env in ((["--allow-open-writes"], {}), ([], {"EXECPLAIN_API_KEY": "k3y"})):
        port = free_port()
        environ = dict(
            os.environ,
            EXECPLAIN_DATABASE_URL=f"sqlite:///{tmp_path / 'db.sqlite'}",
            PYTHONPATH=str(ROOT),
            EXECPLAIN_SEED_ON_START="false",
            **env,
        )
        if not env:
            environ.pop("EXECPLAIN_API_KEY", None)
        proc = subprocess.Popen(
            [sys.executable, "-m", "execplain.service.cli", "serve", "--host", "0.0.0.0", "--port", str(port), "--workers", "1", *args],
            cwd=tmp_path,
            env=environ,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        try:
            deadline = time.monotonic() + 30
            while True:
                try:
                    if httpx.get(f"http://127.0.0.1:{port}/health", timeout=1).status_code == 200:
                        break
                except httpx.TransportError:
                    pass
                assert proc.poll() is None and time.monotonic() < deadline
                time.sleep(0.1)
        finally:
            proc.terminate()
            out, _ = proc.communicate(timeout=15)
        if not env:
            assert "open writes" in out


def test_a_key_no_client_can_send_is_refused_at_start(tmp_path):
    r = _serve(tmp_path, EXECPLAIN_API_KEY="clé")
    assert r.returncode == 2 and "EXECPLAIN_API_KEY" in r.stderr and "ASCII" in r.stderr and "clé" not in r.stderr
    assert not (tmp_path / "db.sqlite").exists()


def test_loopback_hosts_need_no_consent():
    assert all(is_loopback(h) for h in ("127.0.0.1", "127.8.0.1", "::1", "[::1]", "localhost"))
    assert not any(is_loopback(h) for h in ("0.0.0.0", "::", "192.168.1.5", "example.org"))
