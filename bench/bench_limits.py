"""How fast each limit and check against hostile input answers: a real ``execplain serve`` on
loopback (a temporary SQLite file; limits set low by environment where a limit must be reached),
one request at a time over a kept-alive connection, ``--repeat`` times per case.

Printed per case: the status, median and p90 milliseconds from sending to the full answer, and
whether the median is within the target of 100 ms. The stalled body is answered by its timeout
(set to 1 s here), so its row shows how close to the timeout the 408 arrives.

    python bench/bench_limits.py [--repeat 20] [--workers 1]
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import statistics
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import httpx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from bench_service import CONTEXT, free_port, start_server, stop  # noqa: E402

TARGET_MS = 100.0
LIMITS = {
    "EXECPLAIN_MAX_ACTIONS": "0",
    "EXECPLAIN_MAX_OPEN_JOBS": "1",
    "EXECPLAIN_MAX_WAITING_LEARNS": "0",
    "EXECPLAIN_MAX_LISTING_BYTES": "4096",
    "EXECPLAIN_BODY_TIMEOUT_S": "1",
}
GRASP = {
    "action": "grasp_handle",
    "object": "drawer_handle",
    "context": CONTEXT,
    "parameters": {"dx": -0.12, "dy": 0.0, "dz": 0.0},
    "success": True,
}


def _deep(levels: int) -> Any:
    doc: Any = 1
    for _ in range(levels):
        doc = {"a": doc}
    return doc


def _spec(definitions: int) -> dict[str, Any]:
    spec = json.loads((ROOT / "rules" / "specs" / "grasp_handle.json").read_text())
    spec["name"] = "huge"
    spec["definitions"] = {**spec["definitions"], **{f"d{i}": "dx + 1" for i in range(definitions)}}
    return spec


def cases(url: str) -> dict[str, tuple[Callable[[httpx.Client], Any], int]]:
    """Each case: one request, and the status it must answer."""
    big = '{"experiences": [' + json.dumps(GRASP).replace('"dx": -0.12', '"dx": 1' + "0" * 330) + "]}"
    spec = _spec(20_000)
    return {
        "body over MAX_BODY_BYTES (declared 9 MiB)": (lambda c: declared(url, 9 << 20), 413),
        "diagnostics nested 900 levels": (
            lambda c: c.post(f"{url}/v1/experiences", json={"experiences": [dict(GRASP, diagnostics=_deep(900))]}),
            422,
        ),
        "an integer of 331 digits": (
            lambda c: c.post(f"{url}/v1/experiences", content=big, headers={"content-type": "application/json"}),
            422,
        ),
        "a model id of 5,000 digits": (lambda c: c.post(f"{url}/v1/models/{'9' * 5000}/sample", json={"context": CONTEXT}), 422),
        "an object name that is ASP (the injection)": (
            lambda c: c.post(
                f"{url}/v1/experiences", json={"experiences": [dict(GRASP, object="drawer_handle\naccepted(C) :- cand(C).\n%")]}
            ),
            422,
        ),
        "an action name of 10,000 characters": (lambda c: c.post(f"{url}/v1/models", json={"action": "a" * 10_000}), 422),
        "a spec with 20,000 definitions": (lambda c: c.post(f"{url}/v1/actions", json=spec), 422),
        "parameters outside the spec's bounds": (
            lambda c: c.post(f"{url}/v1/experiences", json={"experiences": [dict(GRASP, parameters={"dx": 1e200, "dy": 0.0, "dz": 0.0})]}),
            422,
        ),
        "noise 1e-300": (lambda c: c.post(f"{url}/v1/models", json={"action": "pull", "noise": 1e-300}), 422),
        "an action over MAX_ACTIONS": (lambda c: c.post(f"{url}/v1/actions", json=_spec(0)), 429),
        "a job over MAX_OPEN_JOBS": (
            lambda c: c.post(
                f"{url}/v1/sim/experiments", json={"scenario": "drawer_handle", "n_train": 2, "n_eval": 1, "world": "floating"}
            ),
            429,
        ),
        "a listing page over MAX_LISTING_BYTES": (lambda c: c.get(f"{url}/v1/experiences", params={"limit": 1000}), 200),
    }


class _Status:
    def __init__(self, status_code: int) -> None:
        self.status_code = status_code


def declared(url: str, length: int) -> _Status:
    """A request that declares ``length`` body bytes and sends none: the answer to its headers."""
    host, port = url.rsplit("/", 1)[-1].split(":")
    with socket.create_connection((host, int(port)), timeout=30) as s:
        s.sendall(
            f"POST /v1/experiences HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: {length}\r\n\r\n".encode()
        )
        return _Status(int(s.recv(4096).split(b" ", 2)[1]))


def timed(fn: Callable[[], Any]) -> tuple[float, int]:
    start = time.perf_counter()
    r = fn()
    return (time.perf_counter() - start) * 1000, r.status_code


def busy_learn(url: str, repeat: int) -> list[float]:
    """A learn while another of the same action and object runs: answered 409 at once."""
    out = []
    for _ in range(repeat):
        first = threading.Thread(target=lambda: httpx.post(f"{url}/v1/models", json={"action": "pull", "object": "cup"}, timeout=120))
        first.start()
        time.sleep(0.15)  # let it take its ticket
        ms, status = timed(lambda: httpx.post(f"{url}/v1/models", json={"action": "pull", "object": "cup"}, timeout=120))
        first.join()
        if status == 409:
            out.append(ms)
    return out


def stalled_body(host: str, port: int) -> tuple[float, bytes]:
    """Declare 100 bytes, send 10: seconds until the 408, and its status line."""
    with socket.create_connection((host, port), timeout=30) as s:
        s.sendall(b'POST /v1/experiences HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{"experie')
        start = time.perf_counter()
        data = s.recv(4096)
        return time.perf_counter() - start, data.split(b"\r\n", 1)[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args()
    os.environ.update(LIMITS)
    with tempfile.TemporaryDirectory(prefix="execplain-bench-limits-") as tmp:
        port = free_port()
        proc = start_server(Path(tmp) / "bench.db", port, args.workers, log_level="warning")
        url = f"http://127.0.0.1:{port}"
        try:
            print(
                f"execplain serve --workers {args.workers}, limits {LIMITS}; {args.repeat} requests per case; load {os.getloadavg()[0]:.2f}"
            )
            print(f"{'case':<46} {'status':>6} {'median ms':>10} {'p90 ms':>8}  within {TARGET_MS:g} ms")
            with httpx.Client(timeout=30) as client:
                # the one open job the limit allows, running while the cases are measured; cancelled after (in the
                # floating world, where the README's figures were measured)
                body = {"scenario": "drawer_handle", "n_train": 50, "n_eval": 50, "world": "floating"}
                job = client.post(f"{url}/v1/sim/experiments", json=body).json()["job_id"]
                for name, (request, want) in cases(url).items():
                    runs = [timed(lambda: request(client)) for _ in range(args.repeat)]
                    statuses = {s for _, s in runs}
                    ms = sorted(m for m, _ in runs)
                    med, p90 = statistics.median(ms), ms[int(0.9 * (len(ms) - 1))]
                    ok = "yes" if statuses == {want} and med <= TARGET_MS else "NO"
                    print(f"{name:<46} {'/'.join(map(str, sorted(statuses))):>6} {med:>10.1f} {p90:>8.1f}  {ok}")
                ms, status = timed(lambda: client.delete(f"{url}/v1/jobs/{job}"))
                print(f"{'cancelling the running experiment':<46} {status:>6} {ms:>10.1f} {'':>8}  {'yes' if ms <= TARGET_MS else 'NO'}")
            busy = sorted(busy_learn(url, max(3, args.repeat // 4)))
            if busy:
                print(
                    f"{'a learn while one of its key runs':<46} {409:>6} {statistics.median(busy):>10.1f} "
                    f"{busy[int(0.9 * (len(busy) - 1))]:>8.1f}  {'yes' if statistics.median(busy) <= TARGET_MS else 'NO'}"
                )
            else:
                print("a learn while one of its key runs: no 409 seen (the first learn finished before the second arrived)")
            seconds, line = stalled_body("127.0.0.1", port)
            print(
                f"{'a body stalled (timeout 1 s)':<46} {line.decode(errors='replace').split(' ', 1)[1][:3]:>6} {seconds * 1000:>10.1f}"
                f" {'':>8}  (answered {seconds * 1000 - 1000:+.0f} ms after the timeout)"
            )
        finally:
            stop(proc)


if __name__ == "__main__":
    main()
