"""What the ROS 2 tests share: an rclpy client node with one service client per execplain
service (under a robot's namespace), the node started as ``execplain ros node``, and a discovery
domain of this process's own on this machine only."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import execplain_interfaces.srv as srv
import rclpy
from execplain_interfaces.msg import NamedValues

from tests.serving import ROOT

__all__ = ["ROS_ENV", "WAIT_S", "Ros", "named", "start_node"]

WAIT_S = 30.0
ROS_ENV = {
    "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
    "ROS_DOMAIN_ID": str(20 + os.getpid() % 150),
    "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
}
TYPES = {
    "sample": srv.SampleParameters,
    "explain": srv.Explain,
    "diagnose": srv.Diagnose,
    "record": srv.RecordExperience,
    "learn": srv.Learn,
}


def named(values: dict[str, Any]) -> list[Any]:
    return [NamedValues(name=k, values=[float(x) for x in (v if isinstance(v, list) else [v])]) for k, v in values.items()]


def start_node(url: str, log: Path, *ros_args: str) -> subprocess.Popen[bytes]:
    """``execplain ros node --server url --ros-args ros_args`` with its output appended to ``log``."""
    os.environ.update(ROS_ENV)  # before rclpy.init: this process's clients discover on the same domain only
    env = dict(os.environ, PYTHONPATH=str(ROOT), **ROS_ENV)
    command = [sys.executable, "-m", "execplain.service.cli", "ros", "node", "--server", url]
    if ros_args:
        command += ["--ros-args", *ros_args]
    with open(log, "ab") as out:
        return subprocess.Popen(command, env=env, stdout=out, stderr=subprocess.STDOUT)


class Ros:
    """A plain rclpy client node with one service client per execplain service under ``namespace``."""

    def __init__(self, namespace: str = "") -> None:
        os.environ.update(ROS_ENV)
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("execplain_test_client", context=self.context)
        self.prefix = f"{namespace.rstrip('/')}/execplain"
        self.clients = {name: self.node.create_client(cls, f"{self.prefix}/{name}") for name, cls in TYPES.items()}
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)

    def wait(self) -> None:
        for name, client in self.clients.items():
            assert client.wait_for_service(timeout_sec=WAIT_S), f"{self.prefix}/{name} did not appear"

    def call_async(self, name: str, **fields: Any) -> Any:
        client = self.clients[name]
        return client.call_async(client.srv_type.Request(**fields))

    def call(self, name: str, **fields: Any) -> Any:
        future = self.call_async(name, **fields)
        rclpy.spin_until_future_complete(self.node, future, timeout_sec=WAIT_S, executor=self.executor)
        assert future.done(), f"{self.prefix}/{name} did not answer in {WAIT_S} s"
        return future.result()

    def service_names(self) -> set[str]:
        return {name for name, _ in self.node.get_service_names_and_types()}

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
