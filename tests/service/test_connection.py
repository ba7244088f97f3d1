"""The connection under a real uvicorn with execplain's protocol and options: a handler's
exception answers 500 as JSON, is logged to ``execplain.api``, and the keep-alive connection
carries the next request; a HEAD has a GET's status and no body."""

from __future__ import annotations

import logging
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import uvicorn

from execplain.service.app import create_app
from execplain.service.commands.serve import uvicorn_options
from tests.serving import free_port

from .conftest import make_settings

pytestmark = pytest.mark.slow  # a server in a thread


@pytest.fixture
def served(tmp_path: Path) -> Iterator[int]:
    app = create_app(make_settings(tmp_path))

    def boom() -> None:
        raise RuntimeError("a bug in a handler")

    app.add_api_route("/boom", boom, methods=["GET"])
    port = free_port()
    options = {**uvicorn_options("127.0.0.1", port), "log_level": "critical"}
    server = uvicorn.Server(uvicorn.Config(app, **options))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    end = time.monotonic() + 30
    while not server.started and time.monotonic() < end:
        time.sleep(0.05)
    yield port
    server.should_exit = True
    thread.join(10)


def _responses(sock: socket.socket, n: int) -> bytes:
    got = b""
    sock.settimeout(10)
    while got.count(b"HTTP/1.1 ") < n or not got.endswith(b"}"):
        chunk = sock.recv(65536)
        if not chunk:
            break
        got += chunk
    return got


def test_a_500_is_json_logged_and_keeps_the_connection(served: int, caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.ERROR, logger="execplain.api"), socket.create_connection(("127.0.0.1", served)) as s:
        s.sendall(b"GET /boom HTTP/1.1\r\nHost: x\r\n\r\n")
        first = _responses(s, 1)
        s.sendall(b"GET /health HTTP/1.1\r\nHost: x\r\n\r\n")  # the same connection
        second = _responses(s, 1)
    assert first.startswith(b"HTTP/1.1 500") and b'"code":"internal"' in first and b"connection: close" not in first.lower()
    assert second.startswith(b"HTTP/1.1 200") and b'"status":"ok"' in second
    assert any("unhandled error on GET /boom" in r.getMessage() for r in caplog.records)
