"""Load test of the REST service: wrk (one thread, 16 connections, 6 s per cell) against
the real ``execplain serve`` on loopback with a temporary SQLite file, and, in the same run, a bare
FastAPI echo app served with the same uvicorn settings and worker count (bench/echo_app.py).

Cells: echo (GET and POST of the sample body), ``POST /v1/models/1/sample`` (count 1, the default
method; every candidate stored), ``POST /v1/models/1/explain``, ``GET /health``. Printed per cell:
requests/s, p50, p99, non-2xx answers and socket errors, the server's CPU time per request (all its
processes, user + system: steadier than throughput on a shared machine), and the ratio to the echo
of the same HTTP method. Targets: sample >= 0.35x, explain >= 0.5x, /health >= 0.8x, p99 < 50 ms,
no non-2xx.

    python bench/bench_service.py [--seconds 6] [--connections 16] [--workers N] [--rounds 1] [--log-level info]

Needs ``wrk`` (Debian: ``apt-get install wrk``).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import statistics  # noqa: E402

from execplain.service.commands.serve import available_cores  # noqa: E402

CONTEXT = {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]}
PARAMETERS = {"dx": -0.12, "dy": 0.0, "dz": 0.0}
SAMPLE = {"context": CONTEXT, "count": 1}
EXPLAIN = {"context": CONTEXT, "parameters": PARAMETERS}
TARGETS = {"sample": 0.35, "explain": 0.5, "health": 0.8}
P99_TARGET_MS = 50.0
_UNITS = {"us": 1e-3, "ms": 1.0, "s": 1e3, "m": 60e3}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_up(url: str, proc: subprocess.Popen[bytes], log: Path) -> None:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(url, timeout=1) as r:
                if r.status == 200:
                    return
        except OSError:
            time.sleep(0.1)
        if proc.poll() is not None:
            break
    raise RuntimeError(f"server at {url} did not start:\n{log.read_text()}")


def start(cmd: list[str], env: dict[str, str], cwd: Path, log: Path, probe: str) -> subprocess.Popen[bytes]:
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=open(log, "w"), start_new_session=True)
    wait_up(probe, proc, log)
    return proc


def stop(proc: subprocess.Popen[bytes]) -> None:
    try:
        os.killpg(proc.pid, 15)
        proc.wait(20)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        os.killpg(proc.pid, 9)


def group_cpu_s(pgid: int) -> float:
    """CPU seconds (user + system) of every live process in the group (the server and its workers)."""
    total = 0
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid:  # fields after the name: state, ppid, pgrp, ..., utime (12), stime (13)
            total += int(fields[11]) + int(fields[12])
    return total / os.sysconf("SC_CLK_TCK")


def start_server(db: Path, port: int, workers: int, log_level: str = "info", checkout: Path = ROOT) -> subprocess.Popen[bytes]:
    """``execplain serve`` (from ``checkout``) over the SQLite file ``db`` on loopback; returns once /health answers."""
    env = dict(
        os.environ,
        EXECPLAIN_DATABASE_URL=f"sqlite:///{db}",
        EXECPLAIN_LOG_LEVEL=log_level,
        PYTHONPATH=os.pathsep.join([str(checkout.resolve()), os.environ.get("PYTHONPATH", "")]),
    )
    env.pop("EXECPLAIN_API_KEY", None)
    cmd = [sys.executable, "-m", "execplain.service.cli", "serve", "--port", str(port), "--workers", str(workers)]
    return start(cmd, env, db.parent, db.parent / f"{db.stem}.log", f"http://127.0.0.1:{port}/health")


def lua_post(folder: Path, name: str, body: dict[str, Any] | list[dict[str, Any]]) -> Path:
    """A wrk script POSTing ``body`` (a list: one body after another, round robin per connection)."""
    bodies = body if isinstance(body, list) else [body]
    path = folder / f"{name}.lua"
    table = ", ".join(json.dumps(json.dumps(b)) for b in bodies)
    path.write_text(
        'wrk.method = "POST"\nwrk.headers["Content-Type"] = "application/json"\n'
        f"local bodies = {{{table}}}\nlocal i = 0\n"
        "request = function()\n  i = i % #bodies + 1\n  return wrk.format(nil, nil, nil, bodies[i])\nend\n"
    )
    return path


def varied(n: int, seed: int = 0) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """``n`` sample and explain bodies over different handle boxes and grasp offsets (seeded): the
    same work per request as a robot's stream of scenes, not one request repeated."""
    import numpy as np  # deferred: `--help` starts without it

    rng = np.random.default_rng(seed)
    samples, explains = [], []
    for _ in range(n):
        lo = np.array(CONTEXT["handle_min"]) + rng.uniform(-0.05, 0.05, 3)
        size = np.array(CONTEXT["handle_max"]) - np.array(CONTEXT["handle_min"])
        ctx = {"handle_min": lo.round(4).tolist(), "handle_max": (lo + size * rng.uniform(0.8, 1.2, 3)).round(4).tolist()}
        samples.append({"context": ctx, "count": 1})
        offset = dict(zip(("dx", "dy", "dz"), (np.array([-0.12, 0.0, 0.0]) + rng.normal(0, 0.04, 3)).round(4).tolist()))
        explains.append({"context": ctx, "parameters": offset})
    return samples, explains


def _ms(text: str) -> float:
    m = re.fullmatch(r"([\d.]+)(us|ms|s|m)", text)
    if m is None:
        raise ValueError(f"unexpected wrk latency {text!r}")
    return float(m.group(1)) * _UNITS[m.group(2)]


def run_wrk(url: str, script: Path | None, seconds: float, connections: int, pgid: int | None = None) -> dict[str, Any]:
    cmd = ["wrk", "-t1", f"-c{connections}", f"-d{seconds:g}s", "--latency", "--timeout", "5s"]
    if script is not None:
        cmd += ["-s", str(script)]
    cpu0 = group_cpu_s(pgid) if pgid else 0.0
    out = subprocess.run([*cmd, url], capture_output=True, text=True, check=True).stdout
    cpu = group_cpu_s(pgid) - cpu0 if pgid else 0.0
    done = int(re.search(r"(\d+) requests in", out).group(1))  # type: ignore[union-attr]
    pct = dict(re.findall(r"^\s+(50|99)(?:\.000)?%\s+(\S+)", out, flags=re.M))
    rps = float(re.search(r"Requests/sec:\s+([\d.]+)", out).group(1))  # type: ignore[union-attr]
    non2xx = re.search(r"Non-2xx or 3xx responses:\s+(\d+)", out)
    sock = re.search(r"Socket errors: connect (\d+), read (\d+), write (\d+), timeout (\d+)", out)
    return {
        "rps": rps,
        "p50": _ms(pct["50"]),
        "p99": _ms(pct["99"]),
        "non2xx": int(non2xx.group(1)) if non2xx else 0,
        "socket_errors": sum(int(x) for x in sock.groups()) if sock else 0,
        "cpu_us": cpu / max(done, 1) * 1e6,
    }


def median_cell(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Per figure, the median over rounds (the error counts summed)."""

    out = {k: statistics.median(r[k] for r in runs) for k in ("rps", "p50", "p99", "cpu_us")}
    out.update({k: sum(r[k] for r in runs) for k in ("non2xx", "socket_errors")})
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=6.0, help="wrk duration per cell (default 6)")
    parser.add_argument("--connections", type=int, default=16, help="wrk connections (default 16)")
    parser.add_argument(
        "--workers", type=int, default=None, help=f"uvicorn workers of both servers (default: execplain serve's, {available_cores()})"
    )
    parser.add_argument("--log-level", default="info", help="EXECPLAIN_LOG_LEVEL of the server (default info: the access log is on)")
    parser.add_argument("--rounds", type=int, default=1, help="run every cell this many times, interleaved, and print medians (default 1)")
    parser.add_argument(
        "--vary",
        type=int,
        default=0,
        help="cycle through this many different contexts/parameters (seeded) instead of one body repeated (default 0: one body)",
    )
    parser.add_argument(
        "--compare",
        type=Path,
        default=None,
        help="also serve another checkout of execplain (e.g. `git archive <commit> | tar -x -C DIR`) and measure it in the same run",
    )
    args = parser.parse_args()
    if shutil.which("wrk") is None:
        sys.exit("bench_service.py needs wrk (Debian: apt-get install wrk)")
    workers = args.workers or available_cores()
    with tempfile.TemporaryDirectory(prefix="execplain-bench-") as tmp:
        folder = Path(tmp)
        env = dict(
            os.environ,
            EXECPLAIN_DATABASE_URL=f"sqlite:///{folder / 'bench.db'}",
            EXECPLAIN_LOG_LEVEL=args.log_level,
            PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
        )
        env.pop("EXECPLAIN_API_KEY", None)
        echo_port, port = free_port(), free_port()
        echo_cmd = [
            sys.executable,
            "-c",
            "import sys; from execplain.service.commands.serve import run_uvicorn; "
            f"run_uvicorn('bench.echo_app:create_echo_app', '127.0.0.1', {echo_port}, {workers})",
        ]
        echo = start(echo_cmd, env, ROOT, folder / "echo.log", f"http://127.0.0.1:{echo_port}/echo")
        server = start_server(folder / "bench.db", port, workers, args.log_level)
        other = None
        if args.compare is not None:
            (folder / "other").mkdir()
            other_port = free_port()
            other = start_server(folder / "other" / "bench.db", other_port, workers, args.log_level, args.compare)
        print(
            f"{'one body repeated' if not args.vary else f'{args.vary} different bodies in turn'}; {workers} uvicorn worker(s) each, {os.cpu_count()} CPUs, wrk -t1 -c{args.connections} -d{args.seconds:g}s, "
            f"access log {'on' if args.log_level.lower() in ('debug', 'info') else 'off'}"
        )
        base = f"http://127.0.0.1:{port}"
        sample_body, explain_body = varied(args.vary) if args.vary else (SAMPLE, EXPLAIN)
        cells = [
            ("echo GET", f"http://127.0.0.1:{echo_port}/echo", None, None, echo.pid),
            ("echo POST", f"http://127.0.0.1:{echo_port}/echo", lua_post(folder, "echo", sample_body), None, echo.pid),
            ("sample", f"{base}/v1/models/1/sample", lua_post(folder, "sample", sample_body), "echo POST", server.pid),
            ("explain", f"{base}/v1/models/1/explain", lua_post(folder, "explain", explain_body), "echo POST", server.pid),
            ("health", f"{base}/health", None, "echo GET", server.pid),
        ]
        if other is not None:
            ob, tag = f"http://127.0.0.1:{other_port}", args.compare.name[:5]
            cells += [
                (f"sample {tag}", f"{ob}/v1/models/1/sample", lua_post(folder, "sample", sample_body), "echo POST", other.pid),
                (f"explain {tag}", f"{ob}/v1/models/1/explain", lua_post(folder, "explain", explain_body), "echo POST", other.pid),
                (f"health {tag}", f"{ob}/health", None, "echo GET", other.pid),
            ]
        runs: dict[str, list[dict[str, Any]]] = {name: [] for name, *_ in cells}
        try:
            for name, url, script, _, _ in cells:  # warm: models loaded, clingo grounded in every worker
                run_wrk(url, script, 1, args.connections)
            for _ in range(args.rounds):
                for name, url, script, _, pgid in cells:
                    runs[name].append(run_wrk(url, script, args.seconds, args.connections, pgid))
            results = {name: median_cell(rs) for name, rs in runs.items()}
            if args.rounds > 1:
                print(f"medians of {args.rounds} interleaved rounds")
            print(
                f"{'endpoint':<14}{'req/s':>9}{'p50 ms':>9}{'p99 ms':>9}{'non-2xx':>9}{'sock err':>9}{'CPU us/req':>11}"
                f"{'x echo':>8}{'target':>8}  met"
            )
            for name, _, _, ref, _ in cells:
                r = results[name]
                ratio = r["rps"] / results[ref]["rps"] if ref else None
                goal = TARGETS.get(name)
                met = (
                    ""
                    if goal is None
                    else ("yes" if ratio >= goal and r["p99"] < P99_TARGET_MS and not r["non2xx"] + r["socket_errors"] else "NO")
                )
                print(
                    f"{name:<14}{r['rps']:>9.0f}{r['p50']:>9.2f}{r['p99']:>9.2f}{r['non2xx']:>9}{r['socket_errors']:>9}{r['cpu_us']:>11.0f}"
                    f"{'' if ratio is None else f'{ratio:.2f}':>8}{'' if goal is None else f'>={goal}':>8}  {met}",
                    flush=True,
                )
        finally:
            stop(server)
            stop(echo)
            if other is not None:
                stop(other)
        if "Traceback" in (folder / "bench.log").read_text():
            print((folder / "bench.log").read_text()[-3000:])


if __name__ == "__main__":
    main()
