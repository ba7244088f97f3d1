"""The fleet's closed loop over ROS 2 (``execplain ros demo``): simulated panda-world robots, each
with a node in its own namespace, against one real ``execplain serve``; every episode is stored
exactly once under its robot, and the shared model is relearned from them."""

from __future__ import annotations

import os
from pathlib import Path

import httpx
import pytest

from tests.serving import running_server

if os.environ.get("CI") != "true":
    pytest.importorskip("rclpy")
    pytest.importorskip("execplain_interfaces.srv")

from execplain.service.ros.demo import DemoSettings, run_demo  # noqa: E402
from execplain.service.ros.fleet import Outcome, format_summary, summarise  # noqa: E402
from tests.ros.harness import ROS_ENV  # noqa: E402


@pytest.mark.slow
def test_two_robots_store_every_episode_once_under_their_ids_and_relearn_the_model(tmp_path: Path) -> None:
    os.environ.update(ROS_ENV)  # the demo's nodes inherit this process's discovery domain
    with running_server(tmp_path / "demo.db", tmp_path / "server.log") as url:
        summary = run_demo(DemoSettings(robots=2, episodes=2, explore=1, server=url), folder=tmp_path)
        listed = httpx.get(f"{url}/v1/experiences", params={"limit": 1000}).json()["experiences"]
        last = httpx.get(f"{url}/v1/models/{summary['last_model']['id']}").json()
    outcomes = summary["outcomes"]
    assert len(outcomes) == 2 * 3
    by_id = {e["id"]: e for e in listed if e.get("source") == "robot"}
    assert sorted(by_id) == sorted(o["experience_id"] for o in outcomes)  # each once, nothing else
    for o in outcomes:
        e = by_id[o["experience_id"]]
        assert e["robot_id"] == o["robot"] and e["success"] == o["success"]
        assert (e.get("model_id") is None) == (o["model_id"] is None)
    assert summary["first_model"]["version"] < summary["last_model"]["version"]
    assert last["n_experiences"] >= len(outcomes)
    assert set(summary["robots"]) == {"robot1", "robot2"} and all(r["episodes"] == 3 for r in summary["robots"].values())


def test_the_summary_reports_success_per_robot_and_per_round() -> None:
    outcomes = [
        Outcome("robot1", 1, False, "failure", 1, None, None),
        Outcome("robot2", 1, True, "none", 2, None, None),
        Outcome("robot1", 2, True, "none", 3, 7, 2),
        Outcome("robot2", 2, False, "severe", 4, 7, 2),
    ]
    summary = summarise(outcomes, ["robot1", "robot2"])
    assert summary["robots"]["robot2"] == {"episodes": 2, "successes": 1, "severe": 1, "rate": 0.5}
    assert [r["rate"] for r in summary["rounds"]] == [0.5, 0.5]
    assert summary["rounds"][0]["explored"] == 2 and summary["rounds"][1]["model_versions"] == [2]
    assert "robot2" in format_summary(summary) and "success rate 0.50" in format_summary(summary)
