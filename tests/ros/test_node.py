"""The ROS 2 node against a real ``execplain serve``: every service called from a plain rclpy
client, the same samples as REST for the same request, errors in ok/error/field without the node
dying, and a clean exit on SIGINT. Discovery stays on this machine, on a domain of its own.

Without rclpy (the ros extra and ``execplain ros setup``) these tests skip, except under CI=true,
where CI installs them and a missing rclpy fails."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from typing import Any

import httpx
import pytest

from tests.serving import ROOT, running_server
from tests.synthetic import grasp_experiences

if os.environ.get("CI") == "true":
    import execplain_interfaces.srv as srv
    import rclpy  # CI installs the ros extra: without it this module must fail, not skip
else:
    rclpy = pytest.importorskip("rclpy")
    srv = pytest.importorskip("execplain_interfaces.srv")
from execplain_interfaces.msg import NamedValues  # noqa: E402

DRAWER_CONTEXT = {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]}
BAD_GRASP = {"dx": 0.3, "dy": 0.0, "dz": 0.0}
WAIT_S = 30.0
ROS_ENV = {
    "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
    "ROS_DOMAIN_ID": str(20 + os.getpid() % 150),
    "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
}


def named(values: dict[str, Any]) -> list[Any]:
    return [NamedValues(name=k, values=[float(x) for x in (v if isinstance(v, list) else [v])]) for k, v in values.items()]


class Ros:
    """A plain rclpy client node with one service client per execplain service."""

    def __init__(self) -> None:
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("execplain_test_client", context=self.context)
        self.clients = {
            name: self.node.create_client(cls, f"/execplain/{name}")
            for name, cls in (
                ("sample", srv.SampleParameters),
                ("explain", srv.Explain),
                ("diagnose", srv.Diagnose),
                ("record", srv.RecordExperience),
                ("learn", srv.Learn),
            )
        }

    def wait(self) -> None:
        for name, client in self.clients.items():
            assert client.wait_for_service(timeout_sec=WAIT_S), f"/execplain/{name} did not appear"

    def call(self, name: str, **fields: Any) -> Any:
        client = self.clients[name]
        future = client.call_async(client.srv_type.Request(**fields))
        rclpy.spin_until_future_complete(self.node, future, timeout_sec=WAIT_S, executor=self.executor)
        assert future.done(), f"/execplain/{name} did not answer in {WAIT_S} s"
        return future.result()

    @property
    def executor(self) -> Any:
        if not hasattr(self, "_executor"):
            self._executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        return self._executor

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, subprocess.Popen[bytes], Ros]]:
    os.environ.update(ROS_ENV)  # before rclpy.init: this process's client discovers on the same domain only
    tmp = tmp_path_factory.mktemp("ros")
    with running_server(tmp / "ros.db", tmp / "server.log") as url:
        env = dict(os.environ, PYTHONPATH=str(ROOT), **ROS_ENV)
        with open(tmp / "node.log", "ab") as log:
            node = subprocess.Popen(
                [sys.executable, "-m", "execplain.service.cli", "ros", "node", "--server", url, "--ros-args", "-p", "retries:=2"],
                env=env,
                stdout=log,
                stderr=subprocess.STDOUT,
            )
        ros = Ros()
        try:
            ros.wait()
            yield url, node, ros
        finally:
            ros.close()
            if node.poll() is None:
                node.kill()
                node.wait()


def test_sample_gives_the_same_samples_as_rest_for_the_same_request(served) -> None:
    url, _, ros = served
    res = ros.call("sample", model="1", context=named(DRAWER_CONTEXT), count=3, seed=7)
    assert res.ok, res.error
    rest = httpx.post(f"{url}/v1/models/1/sample", json={"context": DRAWER_CONTEXT, "count": 3, "seed": 7}).json()
    assert [{p.name: p.values[0] for p in s.parameters} for s in res.samples] == [s["parameters"] for s in rest["samples"]]
    assert [s.success_mean for s in res.samples] == [s["success_mean"] for s in rest["samples"]]
    assert res.seed == 7 and all(s.sample_id > 0 and s.mode for s in res.samples)


def test_explain_says_why_parameters_are_rejected_with_literals_and_a_fix(served) -> None:
    _, _, ros = served
    res = ros.call("explain", model="1", context=named(DRAWER_CONTEXT), parameters=named(BAD_GRASP))
    assert res.ok, res.error
    assert not res.accepted and res.text
    assert any(not lit.holds for lit in res.literals) and all(lit.expected in ("true", "false") for lit in res.literals)
    assert {v.name for v in res.fix} == {"dx", "dy", "dz"}


def test_diagnose_finds_the_violated_preconditions_of_a_failure(served) -> None:
    _, _, ros = served
    res = ros.call("diagnose", model="1", context=named(DRAWER_CONTEXT), parameters=named(BAD_GRASP), severity="severe", seed=-1)
    assert res.ok, res.error
    assert res.method == "violation" and res.diagnoses and res.diagnoses[0].literals


def test_recorded_experiences_learn_a_model_the_node_samples_from(served) -> None:
    url, _, ros = served
    ids = []
    for r in grasp_experiences(30, seed=5):
        res = ros.call(
            "record",
            action="grasp_handle",
            object="ros_handle",
            context=named(r["context"]),
            parameters=named(r["parameters"]),
            success=r["success"],
            severity=r.get("severity", ""),
            robot_id="robot1",
        )
        assert res.ok, res.error
        ids.append(res.experience_id)
    stored = httpx.get(f"{url}/v1/experiences", params={"object": "ros_handle"}).json()
    assert sorted(e["id"] for e in stored["experiences"]) == sorted(ids)
    assert all(e["source"] == "robot" and e["robot_id"] == "robot1" for e in stored["experiences"])
    learned = ros.call("learn", action="grasp_handle", object="ros_handle")
    assert learned.ok, learned.error
    assert learned.model_id > 1 and learned.n_experiences == 30 and learned.text
    res = ros.call("sample", model=str(learned.model_id), context=named(DRAWER_CONTEXT), count=1, seed=1)
    assert res.ok or res.field == "", res.error  # a 30-episode model may find no sample; it answers either way


@pytest.mark.parametrize(
    ("name", "fields", "field"),
    [
        ("sample", {"model": "abc", "context": named(DRAWER_CONTEXT)}, "model"),
        ("sample", {"model": "1", "context": named({"handle_min": [0.7, 0.1], "handle_max": [0.9, 0.2, 0.7]})}, "context.handle_min"),
        ("sample", {"model": "1", "context": named(DRAWER_CONTEXT), "method": "best"}, "method"),
        ("explain", {"model": "999999", "context": named(DRAWER_CONTEXT), "parameters": named(BAD_GRASP)}, "model_id"),
        (
            "explain",
            {
                "model": "1",
                "context": named(DRAWER_CONTEXT),
                "parameters": [NamedValues(name="dx", values=[0.1, 0.2]), *named({"dy": 0.0, "dz": 0.0})],
            },
            "parameters.dx",
        ),
        ("record", {"action": "no_such_action", "context": named(DRAWER_CONTEXT), "parameters": named(BAD_GRASP)}, "experiences[0].action"),
        ("learn", {"action": ""}, "action"),
    ],
)
def test_bad_requests_answer_ok_false_naming_the_field_and_the_node_lives_on(served, name, fields, field) -> None:
    _, node, ros = served
    res = ros.call(name, **fields)
    assert not res.ok and res.error and res.field.startswith(field), (res.error, res.field)
    assert node.poll() is None


def test_impossible_learning_answers_an_error(served) -> None:
    _, _, ros = served
    res = ros.call("learn", action="grasp_handle", object="never_seen")
    assert not res.ok and res.error


def test_the_node_shuts_down_cleanly_on_sigint(served) -> None:
    """Last in the module: it stops the shared node."""
    _, node, _ = served
    node.send_signal(signal.SIGINT)
    assert node.wait(timeout=WAIT_S) == 0
