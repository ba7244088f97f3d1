"""Where a request's CPU goes, without sockets or a load generator: the app is driven
in process through ASGI, and each cell is the event-loop thread's CPU time per request (min over
rounds of the mean over N calls: steadier than wall time on a shared machine). Beside each route,
the core call it makes (``sample_parameters`` as the route calls it, ``explain``) timed the same
way, so that route - core is what FastAPI, the middleware, the store hand-off and the response cost.

The ratio ``echo / route`` is the most a route can reach of the bare FastAPI echo's throughput on
the same cores: over the network, both pay the same HTTP parsing on top (wrk: bench_service.py).
The last two rows are the ceilings: the routes with their core call answered from a cache, i.e.
what a route costs around an infinitely fast core.

    python bench/bench_request_cost.py [--calls 1000] [--rounds 5]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import sys
import tempfile
import time
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CONTEXT = {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]}
SAMPLE = {"context": CONTEXT, "count": 1}
EXPLAIN = {"context": CONTEXT, "parameters": {"dx": -0.12, "dy": 0.0, "dz": 0.0}}


def asgi_caller(app: Any) -> Callable[[str, str, bytes], Awaitable[int]]:
    """``call(method, path, body) -> status``: one HTTP request through the ASGI app, in process."""

    async def call(method: str, path: str, body: bytes = b"") -> int:
        scope = {
            "type": "http",
            "asgi": {"version": "3.0"},
            "http_version": "1.1",
            "method": method,
            "scheme": "http",
            "path": path,
            "raw_path": path.encode(),
            "query_string": b"",
            "root_path": "",
            "client": ("127.0.0.1", 1),
            "server": ("127.0.0.1", 80),
            "state": {},
            "headers": [(b"host", b"bench"), (b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())],
        }
        pending = [{"type": "http.request", "body": body, "more_body": False}]
        status = 0

        async def receive() -> dict[str, Any]:
            return pending.pop() if pending else {"type": "http.disconnect"}

        async def send(message: dict[str, Any]) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]

        await app(scope, receive, send)
        return status

    return call


async def per_call_us(fn: Callable[[], Awaitable[Any]], calls: int, rounds: int) -> float:
    """This thread's CPU microseconds per call: min over ``rounds`` of the mean over ``calls``."""
    await fn()
    best = float("inf")
    for _ in range(rounds):
        t = time.thread_time()
        for _ in range(calls):
            await fn()
        best = min(best, (time.thread_time() - t) / calls * 1e6)
    return best


async def measure(calls: int, rounds: int) -> list[tuple[str, float, float | None]]:
    # deferred: `--help` starts without it
    from bench.echo_app import create_echo_app
    from execplain.reasoning.explain import explain
    from execplain.reasoning.sample import sample_parameters
    from execplain.service.api import operations as ops
    from execplain.service.app import create_app

    app, echo = create_app(), create_echo_app()
    call, call_echo = asgi_caller(app), asgi_caller(echo)
    sample_body, explain_body = json.dumps(SAMPLE).encode(), json.dumps(EXPLAIN).encode()
    rows: list[tuple[str, float, float | None]] = []
    async with app.router.lifespan_context(app):
        services = app.state.services
        _, model = ops.model_entry(services, 1)

        async def ok(status: Awaitable[int]) -> None:
            if await status != 200:
                raise RuntimeError("a benchmark request failed")

        async def core_sample() -> None:  # as the route calls it (no trace: rejected candidates are kept only on request)
            sample_parameters(model, CONTEXT, count=1, seed=None)

        async def core_explain() -> None:
            explain(model, CONTEXT, EXPLAIN["parameters"]).to_json()

        rows.append(("echo GET", await per_call_us(lambda: ok(call_echo("GET", "/echo")), calls, rounds), None))
        rows.append(
            ("echo POST (the sample body)", await per_call_us(lambda: ok(call_echo("POST", "/echo", sample_body)), calls, rounds), None)
        )
        rows.append(("GET /health", await per_call_us(lambda: ok(call("GET", "/health")), calls, rounds), None))
        rows.append(
            (
                "POST /v1/models/1/explain",
                await per_call_us(lambda: ok(call("POST", "/v1/models/1/explain", explain_body)), calls, rounds),
                await per_call_us(core_explain, calls, rounds),
            )
        )
        rows.append(
            (
                "POST /v1/models/1/sample (stored)",
                await per_call_us(lambda: ok(call("POST", "/v1/models/1/sample", sample_body)), calls, rounds),
                await per_call_us(core_sample, calls, rounds),
            )
        )
        services.writer.flush()
        # the ceilings: the same routes with the core call answered from a cache (what the route
        # itself costs: parsing, validation, rows, storage hand-off, response), core column 0
        explain_module, sample_module = (
            sys.modules["execplain.reasoning.explain"],
            sys.modules["execplain.reasoning.sample"],
        )  # the package re-exports the functions under these names

        answer = explain(model, CONTEXT, EXPLAIN["parameters"])
        drawn = sample_parameters(model, CONTEXT, count=1, seed=0)
        real_explain, real_sample = explain_module.explain, sample_module.sample_parameters
        explain_module.explain = lambda *a, **k: answer  # type: ignore[assignment]
        sample_module.sample_parameters = lambda *a, **k: drawn  # type: ignore[assignment]
        try:
            rows.append(
                (
                    "  explain, core answer cached",
                    await per_call_us(lambda: ok(call("POST", "/v1/models/1/explain", explain_body)), calls, rounds),
                    0.0,
                )
            )
            rows.append(
                (
                    "  sample, draw cached (stored)",
                    await per_call_us(lambda: ok(call("POST", "/v1/models/1/sample", sample_body)), calls, rounds),
                    0.0,
                )
            )
            services.writer.flush()
        finally:
            explain_module.explain, sample_module.sample_parameters = real_explain, real_sample
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=1000, help="calls per round (default 1000)")
    ap.add_argument("--rounds", type=int, default=5, help="rounds per cell; the fastest counts (default 5)")
    args = ap.parse_args()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    with tempfile.TemporaryDirectory(prefix="execplain-cost-") as tmp:
        os.environ["EXECPLAIN_DATABASE_URL"] = f"sqlite:///{Path(tmp) / 'cost.db'}"
        os.environ.setdefault("EXECPLAIN_LOG_LEVEL", "warning")
        rows = asyncio.run(measure(args.calls, args.rounds))
    echo = {"GET": rows[0][1], "POST": rows[1][1]}
    print(
        f"event-loop thread CPU per request, in process (no sockets); min of {args.rounds} rounds of {args.calls} calls; "
        f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs"
    )
    print(f"{'request':<36}{'route us':>10}{'core us':>10}{'rest us':>10}{'echo/route':>12}")
    for name, route, core in rows:
        ref = echo["GET" if "GET" in name else "POST"]
        rest = "" if core is None else f"{route - core:.0f}"
        print(f"{name:<36}{route:>10.0f}{'' if core is None else f'{core:.0f}':>10}{rest:>10}{ref / route:>12.2f}")


if __name__ == "__main__":
    main()
