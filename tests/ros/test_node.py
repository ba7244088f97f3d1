"""The ROS 2 node against a real ``execplain serve``: every service called from a plain rclpy
client, the same samples as REST for the same request, errors in ok/error/field without the node
dying, and a clean exit on SIGINT. Discovery stays on this machine, on a domain of its own.

Without rclpy (the ros extra and ``execplain ros setup``) these tests skip, except under CI=true,
where CI installs them and a missing rclpy fails."""

from __future__ import annotations

import math
import os
import signal
import subprocess
from collections.abc import Iterator

import httpx
import pytest

from tests.serving import running_server
from tests.synthetic import grasp_experiences

if os.environ.get("CI") == "true":
    import execplain_interfaces.srv as srv
    import rclpy  # CI installs the ros extra: without it this module must fail, not skip
else:
    rclpy = pytest.importorskip("rclpy")
    srv = pytest.importorskip("execplain_interfaces.srv")
from execplain_interfaces.msg import NamedValues  # noqa: E402

from tests.ros.harness import ROS_ENV, WAIT_S, Ros, named, start_node  # noqa: E402

DRAWER_CONTEXT = {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]}
BAD_GRASP = {"dx": 0.3, "dy": 0.0, "dz": 0.0}


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, subprocess.Popen[bytes], Ros]]:
    os.environ.update(ROS_ENV)  # before rclpy.init: this process's client discovers on the same domain only
    tmp = tmp_path_factory.mktemp("ros")
    with running_server(tmp / "ros.db", tmp / "server.log") as url:
        node = start_node(url, tmp / "node.log", "-p", "retries:=2")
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
    assert {v.name for v in res.counterfactual} == {"dx", "dy", "dz"} and res.counterfactual_verified
    assert {v.relation for v in res.violated} == {lit.relation for lit in res.literals if not lit.holds}
    assert all(v.atom.startswith("violated(") and v.actual != v.expected for v in res.violated)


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
        ("sample", {"model": "1", "context": named({"handle_max": [0.9, 0.2, 0.7], "handle_min": [0.7, 0.1]})}, "context[1]"),
        (
            "sample",
            {"model": "1", "context": named({"handle_min": [0.7, float("nan"), 0.5], "handle_max": [0.9, 0.2, 0.7]})},
            "context[0].values[1]",
        ),
        ("sample", {"model": "1", "context": named(DRAWER_CONTEXT), "tau": float("inf")}, "tau"),
        ("sample", {"model": "1", "context": named(DRAWER_CONTEXT), "method": "best"}, "method"),
        ("sample", {"model": "1", "context": named(DRAWER_CONTEXT), "deadline_s": -1.0}, "deadline_s"),
        ("explain", {"model": "999999", "context": named(DRAWER_CONTEXT), "parameters": named(BAD_GRASP)}, "model"),
        (
            "explain",
            {
                "model": "1",
                "context": named(DRAWER_CONTEXT),
                "parameters": [*named({"dy": 0.0}), NamedValues(name="dx", values=[0.1, 0.2]), *named({"dz": 0.0})],
            },
            "parameters[1]",
        ),
        (
            "explain",
            {"model": "1", "context": named(DRAWER_CONTEXT), "parameters": named({**BAD_GRASP, "dz": float("-inf")})},
            "parameters[2].values[0]",
        ),
        ("diagnose", {"model": "1", "context": named(DRAWER_CONTEXT), "parameters": named(BAD_GRASP), "severity": "awful"}, "severity"),
        ("record", {"action": "no_such_action", "context": named(DRAWER_CONTEXT), "parameters": named(BAD_GRASP)}, "action"),
        (
            "record",
            {"action": "grasp_handle", "context": named(DRAWER_CONTEXT), "parameters": named(BAD_GRASP), "time": "yesterday"},
            "time",
        ),
        (
            "record",
            {
                "action": "grasp_handle",
                "context": named(DRAWER_CONTEXT),
                "parameters": named(BAD_GRASP),
                "success": True,
                "severity": "severe",
            },
            "severity",
        ),
        ("learn", {"action": ""}, "action"),
    ],
)
def test_bad_requests_answer_ok_false_naming_the_field_and_the_node_lives_on(served, name, fields, field) -> None:
    _, node, ros = served
    res = ros.call(name, **fields)
    assert not res.ok and res.error and res.field == field, (res.error, res.field)
    assert node.poll() is None


def test_tau_zero_is_requested_as_zero_and_a_negative_tau_is_the_default(served) -> None:
    url, _, ros = served
    zero = ros.call("sample", model="1", context=named(DRAWER_CONTEXT), count=2, seed=3, tau=0.0)
    default = ros.call("sample", model="1", context=named(DRAWER_CONTEXT), count=2, seed=3)
    assert zero.ok and default.ok, (zero.error, default.error)
    rest = httpx.post(f"{url}/v1/models/1/sample", json={"context": DRAWER_CONTEXT, "count": 2, "seed": 3, "tau": 0.0}).json()
    assert [s.success_mean for s in zero.samples] == pytest.approx([s["success_mean"] for s in rest["samples"]], abs=1e-9)


def test_the_severe_risk_bound_is_requested_and_answered_as_over_rest(served) -> None:
    url, _, ros = served
    res = ros.call("sample", model="1", context=named(DRAWER_CONTEXT), count=2, seed=5, max_severe_risk=0.5)
    assert res.ok, res.error
    rest = httpx.post(f"{url}/v1/models/1/sample", json={"context": DRAWER_CONTEXT, "count": 2, "seed": 5, "max_severe_risk": 0.5}).json()
    for got, want in zip(res.samples, rest["samples"], strict=True):
        assert (math.isnan(got.severe_risk) and want.get("severe_risk") is None) or got.severe_risk == pytest.approx(want["severe_risk"])
    bound = rest["summary"].get("max_severe_risk")
    assert (math.isnan(res.max_severe_risk) and bound is None) or res.max_severe_risk == pytest.approx(bound)
    explained = ros.call("explain", model="1", context=named(DRAWER_CONTEXT), parameters=named(BAD_GRASP), max_severe_risk=0.5)
    assert explained.ok and isinstance(list(explained.refusals), list)
    refused = ros.call("sample", model="1", context=named(DRAWER_CONTEXT), max_severe_risk=2.0)
    assert not refused.ok and refused.field == "max_severe_risk", (refused.error, refused.field)


def test_impossible_learning_answers_an_error(served) -> None:
    _, _, ros = served
    res = ros.call("learn", action="grasp_handle", object="never_seen")
    assert not res.ok and res.error


def test_the_node_shuts_down_cleanly_on_sigint(served) -> None:
    """Last in the module: it stops the shared node."""
    _, node, _ = served
    node.send_signal(signal.SIGINT)
    assert node.wait(timeout=WAIT_S) == 0
