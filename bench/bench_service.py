"""Load test of the REST service (issue 5): the real ``execplain serve`` on a loopback port with a
temporary SQLite file, bounded load from httpx async clients; requests per second and p50/p99
latency of ``sample`` (count 1, verified; every candidate stored) and ``explain`` at
concurrency 1 and 16. Targets: p50 under 10 ms, p99 under 50 ms at concurrency 16.

    python bench/bench_service.py [--requests 2000] [--seconds 10] [--concurrency 1 16]
"""
from __future__ import annotations

import argparse
import asyncio
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from typing import Any

import httpx
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CONTEXT = {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]}
PARAMETERS = {"dx": -0.12, "dy": 0.0, "dz": 0.0}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start_server(db: Path, port: int, workers: int) -> subprocess.Popen:
    env = dict(os.environ, EXECPLAIN_DATABASE_URL=f"sqlite:///{db}", EXECPLAIN_LOG_LEVEL="warning", PYTHONPATH=str(ROOT))
    env.pop("EXECPLAIN_API_KEY", None)
    proc = subprocess.Popen([sys.executable, "-m", "service.cli", "serve", "--port", str(port), "--workers", str(workers)],
                            cwd=db.parent, env=env, stdout=subprocess.DEVNULL, stderr=open(db.parent / "server.log", "w"))
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        try:
            if httpx.get(f"http://127.0.0.1:{port}/health", timeout=1).status_code == 200:
                return proc
        except httpx.TransportError:
            time.sleep(0.05)
    proc.kill()
    raise RuntimeError("the server did not start")


class RawConnection:
    """A keep-alive HTTP/1.1 connection that sends one pre-encoded POST and reads the answer.

    httpx's async client costs ~1.6 ms of CPU per request here, which on 2 cores takes one core
    from the server and would measure the client; this costs a few tens of microseconds."""

    def __init__(self, host: str, port: int, path: str, body: dict) -> None:
        data = json.dumps(body).encode()
        self.request = (f"POST {path} HTTP/1.1\r\nHost: {host}:{port}\r\nContent-Type: application/json\r\n"
                        f"Content-Length: {len(data)}\r\n\r\n").encode() + data
        self.host, self.port = host, port

    async def open(self) -> None:
        self.reader, self.writer = await asyncio.open_connection(self.host, self.port)

    async def post(self) -> int:
        self.writer.write(self.request)
        head = await self.reader.readuntil(b"\r\n\r\n")
        status = int(head[9:12])
        length = 0
        for line in head.split(b"\r\n")[1:]:
            if line[:15].lower() == b"content-length:":
                length = int(line[15:])
        await self.reader.readexactly(length)
        return status

    def close(self) -> None:
        self.writer.close()


async def run_cell(url: str, path: str, body: dict, concurrency: int, requests: int, seconds: float, client: str = "raw") -> dict:
    """``requests`` POSTs (or until ``seconds`` pass) from ``concurrency`` clients; latencies in ms."""
    latencies: list[float] = []
    errors = 0
    left = requests
    host, port = url.removeprefix("http://").split(":")
    if client == "httpx":
        limits = httpx.Limits(max_connections=concurrency, max_keepalive_connections=concurrency)
        hx = httpx.AsyncClient(base_url=url, limits=limits, timeout=30)

        async def make() -> Any:
            async def post() -> int:
                return (await hx.post(path, json=body)).status_code
            return post
    else:
        async def make() -> Any:
            conn = RawConnection(host, int(port), path, body)
            await conn.open()
            conns.append(conn)
            return conn.post
    conns: list[RawConnection] = []
    posts = [await make() for _ in range(concurrency)]
    for _ in range(20):  # warm: model loaded, clingo grounded
        await posts[0]()
    stop_at = time.perf_counter() + seconds

    async def worker(post: Any) -> None:
        nonlocal left, errors
        while left > 0 and time.perf_counter() < stop_at:
            left -= 1
            t0 = time.perf_counter()
            status = await post()
            latencies.append((time.perf_counter() - t0) * 1000)
            errors += status != 200

    start = time.perf_counter()
    await asyncio.gather(*(worker(p) for p in posts))
    wall = time.perf_counter() - start
    for conn in conns:
        conn.close()
    if client == "httpx":
        await hx.aclose()
    lat = np.asarray(latencies)
    return {"n": lat.size, "rps": lat.size / wall, "p50": float(np.percentile(lat, 50)), "p99": float(np.percentile(lat, 99)), "errors": errors}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--requests", type=int, default=2000, help="requests per cell (default 2000)")
    parser.add_argument("--seconds", type=float, default=10.0, help="time limit per cell (default 10 s)")
    parser.add_argument("--concurrency", type=int, nargs="+", default=[1, 16])
    parser.add_argument("--workers", type=int, default=1, help="uvicorn worker processes of the server (default 1)")
    parser.add_argument("--client", choices=("raw", "httpx"), default="raw",
                        help="load generator: raw keep-alive HTTP/1.1 over asyncio (default) or httpx.AsyncClient")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="execplain-bench-") as tmp:
        port = free_port()
        t0 = time.perf_counter()
        proc = start_server(Path(tmp) / "bench.db", port, args.workers)
        print(f"server up in {time.perf_counter() - t0:.2f} s (port {port}, {args.workers} worker(s), {os.cpu_count()} CPUs)")
        url = f"http://127.0.0.1:{port}"
        try:
            mid = httpx.get(f"{url}/v1/models", params={"object": "drawer_handle"}).json()["models"][0]["id"]
            cells = [("sample", f"/v1/models/{mid}/sample", {"context": CONTEXT, "count": 1, "verify": True, "seed": 1}),
                     ("explain", f"/v1/models/{mid}/explain", {"context": CONTEXT, "parameters": PARAMETERS})]
            print(f"{'endpoint':<10}{'clients':>8}{'requests':>10}{'req/s':>9}{'p50 ms':>9}{'p99 ms':>9}{'errors':>8}")
            for name, path, body in cells:
                for c in args.concurrency:
                    r = asyncio.run(run_cell(url, path, body, c, args.requests, args.seconds, args.client))
                    print(f"{name:<10}{c:>8}{r['n']:>10}{r['rps']:>9.0f}{r['p50']:>9.2f}{r['p99']:>9.2f}{r['errors']:>8}", flush=True)
        finally:
            proc.terminate()
            proc.wait(15)


if __name__ == "__main__":
    main()
