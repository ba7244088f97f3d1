"""What the ROS 2 node adds to a sample's round trip: /execplain/sample against the same request
over REST, in one run, on one server.

Starts ``execplain serve`` (a temporary SQLite file) and ``execplain ros node``, then
alternates N REST calls (httpx, one kept-alive connection, as the node's client) with N calls of
the ROS service from a plain rclpy client (each a fresh seed, count 1), after a warm-up. Prints
both medians and p90s and the node's overhead (ROS median minus REST median). With
``--stalled``: the node (its default deadline) against a server that accepts connections and never
answers, as a stopped process does; prints when one call, then six calls at once, answered
``ok: false``, and the warnings the node logged. Needs the ros extra and ``execplain ros setup``.

    .venv/bin/python bench/bench_ros.py --calls 300
    .venv/bin/python bench/bench_ros.py --stalled
"""

from __future__ import annotations

import argparse
import os
import shlex
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CONTEXT = {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]}


def p(values: list[float], q: float) -> float:
    return sorted(values)[min(len(values) - 1, int(q * len(values)))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=300, help="calls of each kind (default 300)")
    parser.add_argument("--warmup", type=int, default=30, help="untimed calls of each kind first (default 30)")
    parser.add_argument(
        "--node-args", default="", help="ROS arguments for the node in one string, e.g. '-p max_in_flight:=2' (default none)"
    )
    parser.add_argument("--stalled", action="store_true", help="measure the deadline against a server that never answers")
    args = parser.parse_args()
    if args.stalled:
        stalled()
        return

    import httpx  # deferred: `--help` starts without it

    # optional: needs the ros extra (rclpy) and the built interface package
    import rclpy

    # optional: needs the ros extra (rclpy) and the built interface package
    from execplain_interfaces.msg import NamedValues
    from execplain_interfaces.srv import SampleParameters

    from tests.serving import running_server  # deferred: `--help` starts without it

    ros_env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": str(20 + os.getpid() % 150)}
    os.environ.update(ros_env)
    with tempfile.TemporaryDirectory() as tmp, running_server(Path(tmp) / "bench.db", Path(tmp) / "server.log") as url:
        with open(Path(tmp) / "node.log", "ab") as log:
            node_proc = subprocess.Popen(
                [sys.executable, "-m", "execplain.service.cli", "ros", "node", "--server", url, "--ros-args", *shlex.split(args.node_args)],
                env=dict(os.environ, PYTHONPATH=str(ROOT)),
                stdout=log,
                stderr=subprocess.STDOUT,
            )
        rclpy.init()
        node = rclpy.create_node("bench_ros_client")
        client = node.create_client(SampleParameters, "/execplain/sample")
        executor = rclpy.executors.SingleThreadedExecutor()
        executor.add_node(node)
        try:
            assert client.wait_for_service(timeout_sec=60), "the node did not come up"
            context = [NamedValues(name=k, values=v) for k, v in CONTEXT.items()]
            rest_ms, ros_ms = [], []
            with httpx.Client(base_url=url, timeout=30) as http:
                for i in range(args.warmup + args.calls):
                    body = {"context": CONTEXT, "count": 1, "seed": 2 * i}
                    t = time.perf_counter()
                    r = http.post("/v1/models/1/sample", json=body, headers={"Idempotency-Key": f"bench-{i}"})
                    rest = (time.perf_counter() - t) * 1e3
                    assert r.status_code == 200, r.text
                    t = time.perf_counter()
                    future = client.call_async(SampleParameters.Request(model="1", context=context, count=1, seed=2 * i + 1))
                    executor.spin_until_future_complete(future, timeout_sec=30)
                    ros = (time.perf_counter() - t) * 1e3
                    assert future.done() and future.result().ok, future.result()
                    if i >= args.warmup:
                        rest_ms.append(rest)
                        ros_ms.append(ros)
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
            node_proc.terminate()
            node_proc.wait(20)
    rest_median, ros_median = statistics.median(rest_ms), statistics.median(ros_ms)
    load = os.getloadavg()[0]
    print(f"sample round trip, {args.calls} calls each, load {load:.1f} on {os.cpu_count()} cores")
    print(f"  REST (httpx, keep-alive):  median {rest_median:.2f} ms, p90 {p(rest_ms, 0.9):.2f} ms")
    print(f"  ROS 2 /execplain/sample:   median {ros_median:.2f} ms, p90 {p(ros_ms, 0.9):.2f} ms")
    print(f"  the node adds {ros_median - rest_median:+.2f} ms to the median (target: at most 1 ms)")


def stalled(concurrent: int = 6) -> None:
    """One call, then ``concurrent`` at once, to a node whose server accepts and never answers."""
    # optional: needs the ros extra (rclpy) and the built interface package
    import rclpy
    from execplain_interfaces.msg import NamedValues
    from execplain_interfaces.srv import SampleParameters

    os.environ.update({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": str(20 + os.getpid() % 150)})
    with tempfile.TemporaryDirectory() as tmp, socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen(64)
        url = f"http://127.0.0.1:{listener.getsockname()[1]}"
        log_path = Path(tmp) / "node.log"
        with open(log_path, "ab") as log:
            node_proc = subprocess.Popen(
                [sys.executable, "-m", "execplain.service.cli", "ros", "node", "--server", url],
                env=dict(os.environ, PYTHONPATH=str(ROOT)),
                stdout=log,
                stderr=subprocess.STDOUT,
            )
        rclpy.init()
        node = rclpy.create_node("bench_ros_stalled")
        client = node.create_client(SampleParameters, "/execplain/sample")
        executor = rclpy.executors.SingleThreadedExecutor()
        executor.add_node(node)
        context = [NamedValues(name=k, values=v) for k, v in CONTEXT.items()]
        try:
            assert client.wait_for_service(timeout_sec=60), "the node did not come up"
            for n in (1, concurrent):
                t = time.perf_counter()
                futures = [client.call_async(SampleParameters.Request(model="1", context=context)) for _ in range(n)]
                done: dict[int, float] = {}
                while len(done) < n and time.perf_counter() - t < 120:
                    executor.spin_once(timeout_sec=0.01)
                    for i, f in enumerate(futures):
                        if f.done() and i not in done:
                            done[i] = time.perf_counter() - t
                answers = [f.result() for f in futures if f.done()]
                fields = sorted({a.field for a in answers})
                print(
                    f"{n} call(s) at once: all answered ok=false: {all(not a.ok for a in answers)} (fields {fields}); "
                    f"last at {max(done.values()):.2f} s, first at {min(done.values()):.2f} s; load {os.getloadavg()[0]:.1f}"
                )
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
            node_proc.terminate()
            node_proc.wait(20)
        text = log_path.read_text()
        print(f"node log: {text.count('retrying in')} retry warnings, {text.count('deadline missed')} deadline warnings")
        print("  " + next((line for line in text.splitlines() if "deadline missed" in line), "")[:240])


if __name__ == "__main__":
    main()
