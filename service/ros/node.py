"""The ROS 2 node ``execplain``: services ``execplain/sample``, ``execplain/explain``,
``execplain/diagnose``, ``execplain/record`` and ``execplain/learn`` (``execplain_interfaces``),
relative to the node's namespace (``-r __ns:=/robot1`` serves ``/robot1/execplain/sample``), each
answered through :class:`execplain.client.Client`, so a fleet of robots shares one REST service and
its store.

ROS parameters (read at start): ``server_url``, ``api_key``, ``deadline_s`` (a call's bound, every
retry included; a request's own ``deadline_s`` overrides it), ``timeout_s`` (per HTTP attempt),
``retries``, ``max_in_flight`` (calls beyond it answer ``ok=false`` at once instead of queueing
behind a stalled server) and ``robot_id`` (recorded where a request names none; default: the
namespace). Every error comes back in the response's ``ok``, ``error`` and ``field`` (the
request's own field); every retry and missed deadline is a warning in the node's log; no request
stops the node. SIGINT shuts it down cleanly.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from execplain_interfaces.msg import Cause, Literal, NamedValues, Sample, Violation
from execplain_interfaces.srv import Diagnose, Explain, Learn, RecordExperience, SampleParameters
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node

from execplain.client import Client, DeadlineExceeded, Retry, SamplerOptions
from execplain.rules.errors import ExecplainError, InputError

from .convert import (
    cause_message,
    context_of,
    deadline_of,
    literal_message,
    model_id_of,
    named_values,
    optional,
    optional_number,
    parameters_of,
    preconditions_text,
    ros_field,
    violation_message,
)

__all__ = ["ExecplainNode", "main", "NODE_NAME", "SERVICES", "DEFAULTS"]

NODE_NAME = "execplain"
SERVICES = ("sample", "explain", "diagnose", "record", "learn")
DEFAULTS: dict[str, Any] = {
    "server_url": "http://127.0.0.1:8000",
    "api_key": "",
    "deadline_s": 10.0,
    "timeout_s": 5.0,
    "retries": 4,
    "max_in_flight": 8,
    "robot_id": "",
}


class ExecplainNode(Node):
    """The node; ``overrides`` set the parameters' defaults (the command line's flags)."""

    def __init__(self, **overrides: Any) -> None:
        super().__init__(NODE_NAME)
        for name, default in DEFAULTS.items():
            value = overrides.get(name)
            self.declare_parameter(name, type(default)(value) if value is not None else default)
        url = self.get_parameter("server_url").value
        self.deadline_s = float(self.get_parameter("deadline_s").value)
        if not (math.isfinite(self.deadline_s) and self.deadline_s > 0):
            raise InputError(f"must be a positive number of seconds, got {self.deadline_s}", field="deadline_s")
        self.robot_id = str(self.get_parameter("robot_id").value) or self.get_namespace().strip("/").replace("/", "_")
        self.max_in_flight = max(1, int(self.get_parameter("max_in_flight").value))
        self._slots = threading.BoundedSemaphore(self.max_in_flight)
        self.client = Client(
            url,
            api_key=self.get_parameter("api_key").value or None,
            timeout=float(self.get_parameter("timeout_s").value) or None,
            deadline_s=self.deadline_s,
            retries=int(self.get_parameter("retries").value),
            on_retry=self._retrying,
        )
        group = ReentrantCallbackGroup()  # calls run side by side on the executor's threads
        for srv, name, handler in (
            (SampleParameters, "sample", self._sample),
            (Explain, "explain", self._explain),
            (Diagnose, "diagnose", self._diagnose),
            (RecordExperience, "record", self._record),
            (Learn, "learn", self._learn),
        ):
            # relative: under the node's namespace, so each robot of a fleet has its own services
            self.create_service(srv, f"{NODE_NAME}/{name}", self._guarded(handler), callback_group=group)
        prefix = self.get_namespace().rstrip("/")
        self.get_logger().info(
            f"serving {prefix}/{NODE_NAME}/{{{','.join(SERVICES)}}} for {url} "
            f"(deadline {self.deadline_s:g} s a call, robot_id {self.robot_id or 'none'})"
        )

    def destroy_node(self) -> None:
        self.client.close()
        super().destroy_node()

    def _retrying(self, retry: Retry) -> None:
        left = "" if retry.remaining_s is None else f", {retry.remaining_s:.1f} s of the deadline left"
        self.get_logger().warning(
            f"{retry.method} {retry.path}: attempt {retry.attempt} failed ({retry.reason}); retrying in {retry.wait_s:.2f} s{left}"
        )

    def _guarded(self, handler: Callable[[Any, Any], None]) -> Callable[[Any, Any], Any]:
        """The service callback: the handler fills the response; any error becomes ok=false with
        its words and the request's field; beyond ``max_in_flight`` calls, ok=false at once."""

        def callback(request: Any, response: Any) -> Any:
            if not self._slots.acquire(blocking=False):
                self.get_logger().warning(f"{handler.__name__[1:]}: refused, {self.max_in_flight} calls already waiting on the service")
                response.ok, response.field = False, ""
                response.error = f"busy: {self.max_in_flight} calls already waiting on the service (max_in_flight); try again"
                return response
            try:
                handler(request, response)
                response.ok = True
            except DeadlineExceeded as exc:
                self.get_logger().warning(f"{handler.__name__[1:]}: deadline missed: {exc.message}")
                response.ok, response.error, response.field = False, exc.message, "deadline_s"
            except ExecplainError as exc:
                response.ok, response.error, response.field = False, exc.message, ros_field(exc.field, request)
            except Exception as exc:  # noqa: BLE001 - a robot's bad message must not stop the node
                self.get_logger().error(f"{handler.__name__}: {type(exc).__name__}: {exc}")
                response.ok, response.error, response.field = False, f"internal error: {type(exc).__name__}: {exc}", ""
            finally:
                self._slots.release()
            return response

        return callback

    def _deadline(self, req: Any) -> float:
        return deadline_of(float(req.deadline_s), self.deadline_s)

    def _sample(self, req: Any, res: Any) -> None:
        result = self.client.sample(
            model_id_of(req.model),
            context_of(req.context),
            count=int(req.count) or 1,
            sampler=SamplerOptions(
                method=req.method or None,
                tau=optional_number(float(req.tau), "tau"),
                max_severe_risk=optional_number(float(req.max_severe_risk), "max_severe_risk"),
            ),
            seed=_seed(req.seed),
            deadline_s=self._deadline(req),
        )
        res.samples = [
            Sample(
                parameters=named_values(NamedValues, s.parameters),
                success_mean=optional(s.success_mean),
                success_std=optional(s.success_std),
                severe_risk=optional(s.severe_risk),
                mode=s.mode,
                sample_id=s.id,
            )
            for s in result.samples
        ]
        res.seed = int(result.summary.seed)
        res.max_severe_risk = optional(result.summary.max_severe_risk)

    def _explain(self, req: Any, res: Any) -> None:
        e = self.client.explain(
            model_id_of(req.model),
            context_of(req.context),
            parameters_of(req.parameters),
            tau=optional_number(float(req.tau), "tau"),
            max_severe_risk=optional_number(float(req.max_severe_risk), "max_severe_risk"),
            deadline_s=self._deadline(req),
        )
        res.accepted, res.mode, res.text = bool(e.accepted), e.mode, e.text
        res.literals = [literal_message(Literal, lit) for lit in e.literals]
        res.violated = [violation_message(Violation, v) for v in e.violated]
        if e.counterfactual is not None:
            res.counterfactual = named_values(NamedValues, e.counterfactual.parameters)
            res.counterfactual_verified = bool(e.counterfactual.verified)
        res.counterfactual_note = e.counterfactual_note
        res.success_mean, res.success_std = optional(e.success_mean), optional(e.success_std)
        res.severe_risk, res.max_severe_risk = optional(e.severe_risk), optional(e.max_severe_risk)
        res.refusals = list(e.refusals)

    def _diagnose(self, req: Any, res: Any) -> None:
        d = self.client.diagnose(
            model_id_of(req.model),
            context_of(req.context),
            parameters_of(req.parameters),
            severity=req.severity or None,
            seed=_seed(req.seed),
            deadline_s=self._deadline(req),
        )
        res.method, res.mode, res.text = d.method, d.mode, d.text
        res.diagnoses = [cause_message(Cause, c) for c in d.diagnoses]
        res.correction = named_values(NamedValues, d.correction.parameters) if d.correction is not None else []
        res.correction_success_mean = d.correction.success_mean if d.correction is not None else math.nan
        res.correction_severe_risk = optional(d.correction.severe_risk if d.correction is not None else None)
        res.severe_risk, res.refusals = optional(d.severe_risk), list(d.refusals)

    def _record(self, req: Any, res: Any) -> None:
        record: dict[str, Any] = {
            "action": req.action,
            "context": context_of(req.context),
            "parameters": parameters_of(req.parameters),
            "success": bool(req.success),
            "source": "robot",
        }
        for key, value in (
            ("object", req.object),
            ("severity", req.severity),
            ("robot_id", req.robot_id or self.robot_id),
            ("time", req.time),
        ):
            if value:
                record[key] = value
        if req.model:
            record["model_id"] = int(req.model) if req.model.strip().isdigit() else req.model
        (res.experience_id,) = self.client.record(record, deadline_s=self._deadline(req))

    def _learn(self, req: Any, res: Any) -> None:
        if not req.action:
            raise InputError("must name an action", field="action")
        model = self.client.learn(
            req.action,
            req.object or None,
            entropy_threshold=optional_number(float(req.entropy_threshold), "entropy_threshold"),
            deadline_s=self._deadline(req),
        )
        res.model_id, res.version, res.n_experiences = model.id, model.version, model.n_experiences
        res.text = preconditions_text(model)


def _seed(value: int) -> int | None:
    """-1 (the messages' 'none') as None; any other value goes to the service, which checks it."""
    return None if value == -1 else int(value)


def main(
    server: str | None = None,
    api_key: str | None = None,
    timeout_s: float | None = None,
    retries: int | None = None,
    ros_args: Sequence[str] = (),
    threads: int | None = None,
    deadline_s: float | None = None,
) -> int:
    """Run the node until SIGINT (or a ROS shutdown); ``ros_args`` are ``--ros-args ...`` to rclpy."""
    rclpy.init(args=["execplain", *ros_args])
    node, executor = None, None
    try:
        node = ExecplainNode(server_url=server, api_key=api_key, timeout_s=timeout_s, retries=retries, deadline_s=deadline_s)
        # a thread beyond max_in_flight is always free to refuse a call at once: none queues behind a stalled one
        executor = MultiThreadedExecutor(num_threads=threads or node.max_in_flight + 2)
        executor.add_node(node)
        while rclpy.ok():  # not spin(): a shutdown racing the wait-set's creation can leave spin() waiting for ever
            executor.spin_once(timeout_sec=0.5)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ExecplainError as exc:
        print(f"execplain ros node: {exc.field}: {exc.message}", flush=True)
        return 2
    except Exception:
        # SIGINT or SIGTERM can shut the context down while the executor is between two waits:
        # rclpy then raises RCLError ("the given context is not valid"), not ExternalShutdownException
        if rclpy.ok():
            raise
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
