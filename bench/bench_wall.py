"""The service's second wall under attack: a real ``execplain serve --workers 1``; 3 clients
send 64 MB request headers over and over and 3 clients run the heaviest allowed explain (a spec
at the expression budget), while wrk (C, one connection) measures ``GET /health``; then each
refusal of the wall alone, median and p90 of ``--repeat`` requests from sending to the answer.

Printed: /health's latency percentiles under attack (wrk --latency) beside a quiet run, how many
headers and explains the attackers got through, each refusal's status and milliseconds, and the
load average beside each figure. Needs ``wrk`` (apt-get install wrk).

    python bench/bench_wall.py [--seconds 10] [--repeat 20]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from bench_service import CONTEXT, free_port, start_server, stop  # noqa: E402

TARGET_MS = 100.0
HEADER_MB = 64


def load() -> str:
    return "load {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())


def heavy_spec(limit: int) -> dict[str, Any]:
    """grasp_handle with definitions filling the expression budget (each evaluated for every candidate)."""
    spec = json.loads((ROOT / "rules" / "specs" / "grasp_handle.json").read_text())
    spec["name"] = "grasp_heavy"
    term = " + ".join(["dx * dy - dz * dx"] * 10)  # 20 levels deep at most
    spec.setdefault("definitions", {})
    for i in range(limit):
        spec["definitions"][f"heavy{i}"] = term
    return spec


def register_heaviest(http: Any) -> dict[str, Any]:
    """The heaviest grasp spec the server accepts: definitions added until the budget refuses."""
    n = 60
    while n > 0:
        spec = heavy_spec(n)
        r = http.post("/v1/actions", json=spec)
        if r.status_code == 201:
            return spec
        n -= 1
    raise SystemExit("no heavy spec accepted")


def wrk_health(url: str, seconds: int) -> dict[str, float]:
    out = subprocess.run(
        ["wrk", "--latency", "-t1", "-c1", f"-d{seconds}s", f"{url}/health"], capture_output=True, text=True, check=True
    ).stdout
    found = {}
    for q in ("50", "90", "99"):
        m = re.search(rf"^\s+{q}(?:\.000)?%\s+([\d.]+)(us|ms|s)\s*$", out, re.M)
        if m:
            value, unit = float(m.group(1)), m.group(2)
            found[f"p{q}"] = value / 1000 if unit == "us" else value * 1000 if unit == "s" else value
    m = re.search(r"Requests/sec:\s+([\d.]+)", out)
    found["rps"] = float(m.group(1)) if m else 0.0
    m = re.search(r"Latency\s+\S+\s+\S+\s+([\d.]+)(us|ms|s)", out)
    if m:
        value, unit = float(m.group(1)), m.group(2)
        found["max"] = value / 1000 if unit == "us" else value * 1000 if unit == "s" else value
    return found


def big_header_loop(port: int, stop_at: float, counts: list[int]) -> None:
    filler = b"a" * (1 << 20)
    while time.monotonic() < stop_at:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
                s.sendall(b"GET /health HTTP/1.1\r\nHost: x\r\nX-Big: ")
                for _ in range(HEADER_MB):
                    s.sendall(filler)
        except OSError:  # the server closed it after its limit: what it should do
            counts.append(1)


def explain_loop(url: str, model_id: int, stop_at: float, counts: list[float]) -> None:
    import httpx  # deferred: `--help` starts without it

    body = {"context": CONTEXT, "parameters": {"dx": 0.3, "dy": 0.0, "dz": 0.0}}
    with httpx.Client(base_url=url, timeout=60) as http:
        while time.monotonic() < stop_at:
            t = time.perf_counter()
            r = http.post(f"/v1/models/{model_id}/explain", json=body)
            assert r.status_code == 200, r.text
            counts.append(time.perf_counter() - t)


def refusals(url: str, port: int, repeat: int) -> list[tuple[str, int, float, float]]:
    import httpx  # deferred: `--help` starts without it

    grasp = {"action": "grasp_handle", "object": "drawer_handle", "context": CONTEXT, "parameters": {"dx": -0.1, "dy": 0.0, "dz": 0.0}}
    over = json.loads((ROOT / "rules" / "specs" / "grasp_handle.json").read_text())
    over["name"] = "over_budget"
    over["definitions"] = {f"big{i}": " + ".join(["dx * dy"] * 20) for i in range(30)}
    foreign = json.loads((ROOT / "rules" / "specs" / "grasp_handle.json").read_text())
    foreign["name"] = "foreign"
    foreign["definitions"] = {"reach": "\uff44x + dy"}
    cases: list[tuple[str, str, str, Any, dict[str, str] | list[tuple[str, str]]]] = [
        ("431 100+ header fields", "GET", "/v1/models", None, [(f"x-h{i}", "v") for i in range(150)]),
        ("431 a 20 KB header in one read", "GET", "/v1/models", None, {"x-big": "a" * 20_000}),
        ("422 two X-API-Keys", "GET", "/v1/models", None, [("x-api-key", "a"), ("x-api-key", "b")]),
        ("422 cursor 2**63", "GET", "/v1/experiences?cursor=9223372036854775808", None, {}),
        ("422 path id 01", "GET", "/v1/models/01", None, {}),
        ("200 HEAD /v1/models/1", "HEAD", "/v1/models/1", None, {}),
        (
            "415 charset utf-16",
            "POST",
            "/v1/experiences",
            json.dumps({"experiences": [grasp]}),
            {"content-type": "application/json; charset=utf-16"},
        ),
        (
            "422 time with a control character",
            "POST",
            "/v1/experiences",
            json.dumps({"experiences": [{**grasp, "time": "2026-01-01\n\x1b[31mFAKE"}]}),
            {"content-type": "application/json"},
        ),
        (
            "422 severity none with success false",
            "POST",
            "/v1/experiences",
            json.dumps({"experiences": [{**grasp, "success": False, "severity": "none"}]}),
            {"content-type": "application/json"},
        ),
        ("422 a full-width letter in an expression", "POST", "/v1/actions", json.dumps(foreign), {"content-type": "application/json"}),
        ("422 a spec over the expression budget", "POST", "/v1/actions", json.dumps(over), {"content-type": "application/json"}),
    ]
    rows = []
    with httpx.Client(base_url=url, timeout=30) as http:
        for name, method, path, body, headers in cases:
            ms, status = [], 0
            for _ in range(repeat):
                t = time.perf_counter()
                r = http.request(method, path, content=body, headers=headers)
                ms.append((time.perf_counter() - t) * 1000)
                status = r.status_code
            rows.append((name, status, statistics.median(ms), sorted(ms)[int(0.9 * len(ms))]))
    # a header over the limit: from the first byte sent to the server's 400 (it stops reading past
    # its limit, so a 64 MB header costs it what a 1 MB one does)
    payload = b"GET /health HTTP/1.1\r\nHost: x\r\nX-Big: " + b"a" * (1 << 20)
    ms, got = [], b""
    for _ in range(repeat):
        with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
            t = time.perf_counter()
            try:
                s.sendall(payload)
            except OSError:
                pass
            try:
                got = s.recv(100)
            except OSError:
                got = b""
            ms.append((time.perf_counter() - t) * 1000)
    rows.append(
        ("400 a header past 16 KiB (first byte to the answer)", int(got[9:12] or 0), statistics.median(ms), sorted(ms)[int(0.9 * len(ms))])
    )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=int, default=10, help="seconds of wrk per run (default 10)")
    parser.add_argument("--repeat", type=int, default=20, help="requests per refusal (default 20)")
    args = parser.parse_args()
    if shutil.which("wrk") is None:
        raise SystemExit("needs wrk (apt-get install wrk)")
    # deferred: `--help` starts without them
    import httpx

    from execplain.rules.spec_check import SPEC_LIMITS  # deferred with httpx

    with tempfile.TemporaryDirectory() as tmp:
        port = free_port()
        proc = start_server(Path(tmp) / "wall.db", port, 1)
        url = f"http://127.0.0.1:{port}"
        try:
            with httpx.Client(base_url=url, timeout=120) as http:
                spec = register_heaviest(http)
                seeds = [json.loads(line) for line in (ROOT / "service/seed_data/experiences.jsonl").read_text().splitlines()]
                records = [
                    {**e, "action": spec["name"]} for e in seeds if e["action"] == "grasp_handle" and e.get("object") == "drawer_handle"
                ]
                for r in records:
                    r.pop("id", None)
                assert http.post("/v1/experiences", json={"experiences": records}).status_code == 201
                learned = http.post("/v1/models", json={"action": spec["name"], "object": "drawer_handle"})
                assert learned.status_code == 201, learned.text
                model_id = learned.json()["id"]
                t = time.perf_counter()
                http.post(f"/v1/models/{model_id}/explain", json={"context": CONTEXT, "parameters": {"dx": 0.3, "dy": 0.0, "dz": 0.0}})
                first = time.perf_counter() - t
            print(
                f"heaviest spec: {len(spec['definitions'])} definitions within {SPEC_LIMITS['expression_nodes']} expression nodes; first explain {first * 1000:.0f} ms"
            )
            quiet = wrk_health(url, args.seconds)
            print(
                f"/health quiet:        p50 {quiet['p50']:.2f} ms, p90 {quiet['p90']:.2f} ms, p99 {quiet['p99']:.2f} ms, max {quiet.get('max', 0):.1f} ms, {quiet['rps']:.0f} req/s; {load()}"
            )
            stop_at = time.monotonic() + args.seconds + 2
            headers: list[int] = []
            explains: list[float] = []
            threads = [threading.Thread(target=big_header_loop, args=(port, stop_at, headers)) for _ in range(3)]
            threads += [threading.Thread(target=explain_loop, args=(url, model_id, stop_at, explains)) for _ in range(3)]
            for th in threads:
                th.start()
            time.sleep(1)
            attacked = wrk_health(url, args.seconds)
            for th in threads:
                th.join()
            ok = attacked["p99"] < TARGET_MS
            print(
                f"/health under attack: p50 {attacked['p50']:.2f} ms, p90 {attacked['p90']:.2f} ms, p99 {attacked['p99']:.2f} ms, max {attacked.get('max', 0):.1f} ms, "
                f"{attacked['rps']:.0f} req/s (target p99 < {TARGET_MS:.0f} ms: {'met' if ok else 'MISSED'}); {load()}"
            )
            print(
                f"  meanwhile: {len(headers)} {HEADER_MB} MB headers refused, {len(explains)} heavy explains "
                f"(median {statistics.median(explains) * 1000:.0f} ms each)"
                if explains
                else "  no explain finished"
            )
            print(f"refusals, {args.repeat} requests each ({load()}):")
            for name, status, median, p90 in refusals(url, port, args.repeat):
                print(f"  {name:<58} {status}  median {median:7.2f} ms  p90 {p90:7.2f} ms  {'ok' if median < TARGET_MS else 'OVER'}")
        finally:
            stop(proc)


if __name__ == "__main__":
    main()
