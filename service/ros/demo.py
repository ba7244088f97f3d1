"""``execplain ros demo``: a fleet's closed loop over ROS 2. One ``execplain ros node`` per robot
in its own namespace (``/robot1``, ``/robot2``, ...) in front of one REST service; each simulated
robot (a ROS 2 node of that namespace, executing in the PyBullet world) asks
``/<robot>/execplain/sample``, executes, records through ``/<robot>/execplain/record``, and after
each round of episodes the fleet asks ``/<robot>/execplain/learn`` for a new version of the shared
model. As in the paper's Algorithm 1, the fleet first explores for ``explore`` rounds with the
scenario's training sampler (the demo's own server starts with an empty store); a robot whose
model finds no sample explores too (recorded without a proposing model)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import rclpy
from execplain_interfaces.msg import NamedValues
from execplain_interfaces.srv import Learn, RecordExperience, SampleParameters

from execplain.rules.errors import ExecplainError
from execplain.sim.protocol import Trial, episode_rng, episode_seed, prepare_scene, run_trial, training_parameters
from execplain.sim.scenarios import scenario as get_scenario

from .fleet import Outcome, summarise

__all__ = ["DemoSettings", "DemoError", "run_demo"]

PHASE = "eval"  # scenes of the evaluation phase: none of them is among the seed data's training scenes


class DemoError(ExecplainError):
    """The demo could not run (a node or the server did not start, a call kept failing)."""


@dataclass(frozen=True)
class DemoSettings:
    robots: int = 2
    episodes: int = 5  # per robot, after exploring
    explore: int = 10  # rounds of the training sampler before the first model
    scenario: str = "drawer_handle"
    world: str = "panda"
    seed: int = 0
    server: str | None = None  # None: start an ``execplain serve`` of its own on a temporary database
    learn_every: int = 1  # rounds between relearning
    call_timeout_s: float = 30.0  # the longest the demo waits for one ROS answer (the node's deadline is shorter)

    def robot_names(self) -> list[str]:
        return [f"robot{i + 1}" for i in range(self.robots)]


def _named(values: dict[str, Any]) -> list[Any]:
    return [NamedValues(name=k, values=[float(x) for x in (v if isinstance(v, list) else [v])]) for k, v in values.items()]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "execplain.service.cli", *args]


@contextmanager
def _server(folder: Path) -> Iterator[str]:
    """``execplain serve`` (one worker) on a free port over a SQLite file in ``folder``."""
    import httpx  # deferred: only the demo's own server needs it

    port = _free_port()
    env = dict(os.environ, EXECPLAIN_DATABASE_URL=f"sqlite:///{folder / 'fleet.db'}", EXECPLAIN_SEED_ON_START="false")
    env.pop("EXECPLAIN_API_KEY", None)
    with open(folder / "server.log", "ab") as log:
        proc = subprocess.Popen(
            _cli("serve", "--port", str(port), "--workers", "1"), env=env, stdout=log, stderr=subprocess.STDOUT, cwd=folder
        )
    url = f"http://127.0.0.1:{port}"
    try:
        end = time.monotonic() + 60
        while True:
            try:
                if httpx.get(f"{url}/health", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            if proc.poll() is not None or time.monotonic() > end:
                raise DemoError(f"the server did not start (see {folder / 'server.log'})", field="server")
            time.sleep(0.2)
        yield url
    finally:
        _stop(proc)


class _Robot:
    """A simulated robot's ROS 2 side: a node in its namespace with its three service clients."""

    def __init__(self, name: str, context: Any, timeout_s: float) -> None:
        self.name, self.timeout_s = name, timeout_s
        self.node = rclpy.create_node("robot", namespace=f"/{name}", context=context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        # relative names: resolved under the robot's namespace, as its execplain node serves them
        self.sample: Any = self.node.create_client(SampleParameters, "execplain/sample")
        self.record: Any = self.node.create_client(RecordExperience, "execplain/record")
        self.learn: Any = self.node.create_client(Learn, "execplain/learn")

    def wait(self, seconds: float) -> None:
        for client in (self.sample, self.record, self.learn):
            if not client.wait_for_service(timeout_sec=seconds):
                raise DemoError(f"{client.srv_name} did not appear within {seconds:g} s", field="robots")

    def call(self, client: Any, **fields: Any) -> Any:
        future = client.call_async(client.srv_type.Request(**fields))
        self.executor.spin_until_future_complete(future, timeout_sec=self.timeout_s)
        if not future.done():
            raise DemoError(f"{client.srv_name} did not answer within {self.timeout_s:g} s", field="robots")
        return future.result()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def _learned(robot: _Robot, action: str, obj: str, say: Callable[[str], None]) -> tuple[int, int] | None:
    """A new model version, or None where the experiences so far teach none (the fleet explores on)."""
    res = robot.call(robot.learn, action=action, object=obj)
    if not res.ok:
        say(f"no model yet ({res.error})")
        return None
    say(f"model {res.model_id} (version {res.version}) learned from {res.n_experiences} experiences")
    return int(res.model_id), int(res.version)


def run_demo(settings: DemoSettings, say: Callable[[str], None] = lambda line: None, folder: Path | None = None) -> dict[str, Any]:
    """Run the closed loop; returns the summary (service.ros.fleet.summarise) with the outcomes,
    the first and the last model, and the server's URL."""
    if settings.robots < 1 or settings.episodes < 1 or settings.learn_every < 1 or settings.explore < 0:
        raise DemoError("robots, episodes and learn_every must each be at least 1, explore at least 0", field="robots")
    entry = get_scenario(settings.scenario)
    robots = settings.robot_names()
    with ExitStack() as stack:
        work = folder or Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="execplain-fleet-")))
        url = settings.server or stack.enter_context(_server(work))
        nodes = []
        for name in robots:
            with open(work / f"{name}-node.log", "ab") as log:
                nodes.append(
                    subprocess.Popen(
                        _cli("ros", "node", "--server", url, "--ros-args", "-r", f"__ns:=/{name}"), stdout=log, stderr=subprocess.STDOUT
                    )
                )
        for proc in nodes:
            stack.callback(_stop, proc)
        context = rclpy.context.Context()
        rclpy.init(context=context)
        stack.callback(rclpy.try_shutdown, context=context)
        fleet = [_Robot(name, context, settings.call_timeout_s) for name in robots]
        for robot in fleet:
            stack.callback(robot.close)
            robot.wait(60.0)
        say(f"{len(fleet)} robots, one node each: " + ", ".join(f"/{r}/execplain/*" for r in robots) + f" -> {url}")
        model = None if settings.explore else _learned(fleet[0], entry.action, entry.object, say)
        first = model
        outcomes: list[Outcome] = []
        rounds = settings.explore + settings.episodes
        for rnd in range(rounds):
            for r, robot in enumerate(fleet):
                index = rnd * len(fleet) + r
                scene, context_values = prepare_scene(settings.scenario, settings.seed, PHASE, index, settings.world)
                seed = episode_seed(settings.seed, PHASE, index)
                drawn = None
                if model is not None:
                    drawn = robot.call(robot.sample, model=str(model[0]), context=_named(context_values), count=1, seed=seed % 2**31)
                proposed = model if drawn is not None and drawn.ok else None
                if drawn is not None and drawn.ok:
                    parameters = {p.name: float(p.values[0]) for p in drawn.samples[0].parameters}
                else:  # no sample: explore as the robot did before any model
                    parameters = training_parameters(settings.scenario, context_values, episode_rng(settings.seed, PHASE, index))
                trial = Trial(settings.scenario, PHASE, index, seed, scene, context_values, parameters, None, settings.world)
                episode = run_trial(trial)
                stored = robot.call(
                    robot.record,
                    action=entry.action,
                    object=entry.object,
                    context=_named(episode.experience["context"]),
                    parameters=_named(episode.experience["parameters"]),
                    success=episode.success,
                    severity=episode.severity,
                    model=str(proposed[0]) if proposed else "",
                )
                if not stored.ok:
                    raise DemoError(f"{robot.record.srv_name}: {stored.error}", field=stored.field or "record")
                outcomes.append(
                    Outcome(
                        robot.name,
                        rnd + 1,
                        episode.success,
                        episode.severity,
                        int(stored.experience_id),
                        proposed[0] if proposed else None,
                        proposed[1] if proposed else None,
                    )
                )
            rate = sum(o.success for o in outcomes if o.round == rnd + 1) / len(fleet)
            how = f"model version {model[1]}" if model is not None else "exploring"
            say(f"round {rnd + 1}/{rounds}: success {rate:.2f} ({how})")
            learning = rnd + 1 >= settings.explore and (rnd + 1 - settings.explore) % settings.learn_every == 0
            if learning and rnd + 1 < rounds:  # each robot's node in turn asks for the new version
                model = _learned(fleet[rnd % len(fleet)], entry.action, entry.object, say) or model
                first = first or model
        last = _learned(fleet[0], entry.action, entry.object, say)
        summary = summarise(outcomes, robots)
        summary.update(
            first_model=None if first is None else {"id": first[0], "version": first[1]},
            last_model=None if last is None else {"id": last[0], "version": last[1]},
            server=url,
            outcomes=[vars(o) for o in outcomes],
        )
        return summary
