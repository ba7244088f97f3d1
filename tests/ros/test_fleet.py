"""A fleet over ROS 2: nodes in their own namespaces against one real ``execplain serve`` (each
record stored once, under its robot), and a stalled server answered within the deadline, with a
warning for every retry and missed deadline, however many calls wait."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from tests.serving import running_server
from tests.synthetic import grasp_experiences

if os.environ.get("CI") == "true":
    import execplain_interfaces.srv  # noqa: F401  (CI installs the ros extra: without it this module must fail)
    import rclpy
else:
    rclpy = pytest.importorskip("rclpy")
    pytest.importorskip("execplain_interfaces.srv")

from tests.ros.harness import WAIT_S, Ros, named, start_node  # noqa: E402

DRAWER_CONTEXT = {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]}
ROBOTS = ("robot1", "robot2")
pytestmark = pytest.mark.slow


def _stop(node: subprocess.Popen[bytes]) -> None:
    if node.poll() is None:
        node.kill()
        node.wait()


@pytest.fixture(scope="module")
def fleet(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, dict[str, Ros], Path]]:
    tmp = tmp_path_factory.mktemp("fleet")
    with running_server(tmp / "fleet.db", tmp / "server.log") as url:
        nodes = [start_node(url, tmp / f"{robot}.log", "-r", f"__ns:=/{robot}") for robot in ROBOTS]
        clients = {robot: Ros(f"/{robot}") for robot in ROBOTS}
        try:
            for ros in clients.values():
                ros.wait()
            yield url, clients, tmp
        finally:
            for ros in clients.values():
                ros.close()
            for node in nodes:
                _stop(node)


def test_each_node_serves_only_under_its_own_namespace(fleet) -> None:
    _, clients, _ = fleet
    names = clients["robot1"].service_names()
    for robot in ROBOTS:
        assert {f"/{robot}/execplain/{s}" for s in ("sample", "explain", "diagnose", "record", "learn")} <= names
    assert not any(n.startswith("/execplain/") for n in names)


def test_two_namespaced_nodes_store_each_record_once_under_its_robot(fleet) -> None:
    url, clients, _ = fleet
    per_robot = 100
    for robot, ros in clients.items():
        for r in grasp_experiences(per_robot, seed=len(robot) + int(robot[-1])):
            res = ros.call(
                "record",
                action="grasp_handle",
                object="fleet_handle",
                context=named(r["context"]),
                parameters=named(r["parameters"]),
                success=r["success"],
                severity=r.get("severity", ""),
            )
            assert res.ok, res.error
    stored = httpx.get(f"{url}/v1/experiences", params={"object": "fleet_handle", "limit": 1000}).json()["experiences"]
    assert len(stored) == per_robot * len(ROBOTS)
    assert sorted(e["robot_id"] for e in stored) == sorted(r for r in ROBOTS for _ in range(per_robot))


def test_a_sample_through_one_namespace_stores_one_sample(fleet) -> None:
    url, clients, _ = fleet
    body = {"context": DRAWER_CONTEXT, "count": 1}
    before = httpx.post(f"{url}/v1/models/1/sample", json={**body, "seed": 10}).json()["samples"][0]["id"]
    res = clients["robot2"].call("sample", model="1", context=named(DRAWER_CONTEXT), count=1, seed=11)
    after = httpx.post(f"{url}/v1/models/1/sample", json={**body, "seed": 12}).json()["samples"][0]["id"]
    assert res.ok, res.error
    assert (before, res.samples[0].sample_id, after) == (before, before + 1, before + 2)  # one row, not one per node


@pytest.fixture
def stalled(tmp_path: Path) -> Iterator[tuple[Ros, Path]]:
    """A node whose server accepts connections and never answers (as a stopped process does)."""
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(64)
    url = f"http://127.0.0.1:{listener.getsockname()[1]}"
    log = tmp_path / "stalled.log"
    node = start_node(url, log, "-r", "__ns:=/stalled", "-p", "deadline_s:=2.0", "-p", "timeout_s:=0.8", "-p", "max_in_flight:=8")
    ros = Ros("/stalled")
    try:
        ros.wait()
        yield ros, log
    finally:
        ros.close()
        _stop(node)
        listener.close()


def _log_text(log: Path, needle: str, count: int = 1) -> str:
    end = time.monotonic() + 5  # the node's log reaches the file a moment after its answer
    while (text := log.read_text()).count(needle) < count and time.monotonic() < end:
        time.sleep(0.05)
    return text


def test_a_stalled_server_answers_ok_false_within_the_deadline_with_warnings(stalled) -> None:
    ros, log = stalled
    res = ros.call("sample", model="1", context=named(DRAWER_CONTEXT))
    assert not res.ok and res.field == "deadline_s" and "within the deadline of 2 s" in res.error
    text = _log_text(log, "deadline missed")
    assert "WARN" in text and "retrying" in text and "deadline missed" in text


def test_six_calls_to_a_stalled_server_all_answer_without_queueing(stalled) -> None:
    """Each ends at its own deadline (bench/bench_ros.py --stalled measures when)."""
    ros, log = stalled
    futures = [
        ros.call_async("explain", model="1", context=named(DRAWER_CONTEXT), parameters=named({"dx": 0.0, "dy": 0.0, "dz": 0.0}))
        for _ in range(6)
    ]
    end = time.monotonic() + WAIT_S
    while not all(f.done() for f in futures) and time.monotonic() < end:
        rclpy.spin_once(ros.node, executor=ros.executor, timeout_sec=0.05)
    assert all(f.done() for f in futures)
    assert all(not f.result().ok and f.result().field == "deadline_s" for f in futures)
    assert _log_text(log, "explain: deadline missed", 6).count("explain: deadline missed") == 6


def test_a_request_deadline_overrides_the_nodes(stalled) -> None:
    ros, _ = stalled
    res = ros.call("learn", action="grasp_handle", deadline_s=0.5)
    assert not res.ok and res.field == "deadline_s" and "within the deadline of 0.5 s" in res.error


def test_the_docs_launch_example_runs_two_robots_as_this_module_starts_them() -> None:
    """The nodes above are started with the launch example's arguments (ros2 launch itself is not installed)."""
    text = (Path(__file__).parents[2] / "docs" / "ros2.md").read_text(encoding="utf-8")
    launch = next(b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "generate_launch_description" in b)
    compile(launch, "execplain.launch.py", "exec")
    launch = " ".join(launch.replace("[", "[ ").split()).replace("[ ", "[")  # one line, as the checks spell it
    assert '"-r", f"__ns:=/{robot}"' in launch and 'node("robot1")' in launch and 'node("robot2")' in launch
    assert '"execplain", "ros", "node", "--server"' in launch and '"execplain", "serve"' in launch
