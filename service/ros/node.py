"""The ROS 2 node ``execplain``: services ``/execplain/sample``, ``/execplain/explain``,
``/execplain/diagnose``, ``/execplain/record`` and ``/execplain/learn`` (``execplain_interfaces``),
each answered through :class:`execplain.client.Client`, so a fleet of robots shares one REST
service and its store.

ROS parameters (read at start): ``server_url``, ``api_key``, ``timeout_s`` (per HTTP attempt),
``retries``. Every error comes back in the response's ``ok``, ``error`` and ``field``; no request
stops the node. SIGINT shuts it down cleanly.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from execplain_interfaces.msg import Cause, Literal, NamedValues, Sample
from execplain_interfaces.srv import Diagnose, Explain, Learn, RecordExperience, SampleParameters
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node

from execplain.client import Client
from execplain.rules.errors import ExecplainError, InputError

from .convert import cause_message, context_of, literal_message, model_id_of, named_values, optional, parameters_of, preconditions_text

__all__ = ["ExecplainNode", "main", "NODE_NAME", "DEFAULTS"]

NODE_NAME = "execplain"
DEFAULTS: dict[str, Any] = {"server_url": "http://127.0.0.1:8000", "api_key": "", "timeout_s": 30.0, "retries": 4}


class ExecplainNode(Node):
    """The node; ``overrides`` set the parameters' defaults (the command line's flags)."""

    def __init__(self, **overrides: Any) -> None:
        super().__init__(NODE_NAME)
        for name, default in DEFAULTS.items():
            value = overrides.get(name)
            self.declare_parameter(name, type(default)(value) if value is not None else default)
        url = self.get_parameter("server_url").value
        self.client = Client(
            url,
            api_key=self.get_parameter("api_key").value or None,
            timeout=float(self.get_parameter("timeout_s").value),
            retries=int(self.get_parameter("retries").value),
        )
        group = ReentrantCallbackGroup()  # calls run side by side on the executor's threads
        for srv, name, handler in (
            (SampleParameters, "sample", self._sample),
            (Explain, "explain", self._explain),
            (Diagnose, "diagnose", self._diagnose),
            (RecordExperience, "record", self._record),
            (Learn, "learn", self._learn),
        ):
            self.create_service(srv, f"/{NODE_NAME}/{name}", self._guarded(handler), callback_group=group)
        self.get_logger().info(f"serving /{NODE_NAME}/{{sample,explain,diagnose,record,learn}} for {url}")

    def destroy_node(self) -> None:
        self.client.close()
        super().destroy_node()

    def _guarded(self, handler: Callable[[Any, Any], None]) -> Callable[[Any, Any], Any]:
        """The service callback: the handler fills the response; any error becomes ok=false with its words and field."""

        def callback(request: Any, response: Any) -> Any:
            try:
                handler(request, response)
                response.ok = True
            except ExecplainError as exc:
                response.ok, response.error, response.field = False, exc.message, exc.field or ""
            except Exception as exc:  # noqa: BLE001 - a robot's bad message must not stop the node
                self.get_logger().error(f"{handler.__name__}: {type(exc).__name__}: {exc}")
                response.ok, response.error, response.field = False, f"internal error: {type(exc).__name__}: {exc}", ""
            return response

        return callback

    def _sample(self, req: Any, res: Any) -> None:
        result = self.client.sample(
            model_id_of(req.model),
            context_of(req.context),
            count=int(req.count) or 1,
            method=req.method or None,
            tau=float(req.tau) or None,
            seed=_seed(req.seed),
        )
        res.samples = [
            Sample(
                parameters=named_values(NamedValues, s.parameters),
                success_mean=optional(s.success_mean),
                success_std=optional(s.success_std),
                mode=s.mode,
                sample_id=s.id,
            )
            for s in result.samples
        ]
        res.seed = int(result.summary.seed)

    def _explain(self, req: Any, res: Any) -> None:
        e = self.client.explain(model_id_of(req.model), context_of(req.context), parameters_of(req.parameters))
        res.accepted, res.mode, res.text = bool(e.accepted), e.mode, e.text
        res.literals = [literal_message(Literal, lit) for lit in e.literals]
        res.fix = named_values(NamedValues, e.counterfactual.parameters) if e.counterfactual is not None else []
        res.success_mean, res.success_std = optional(e.success_mean), optional(e.success_std)

    def _diagnose(self, req: Any, res: Any) -> None:
        d = self.client.diagnose(
            model_id_of(req.model),
            context_of(req.context),
            parameters_of(req.parameters),
            severity=req.severity or None,
            seed=_seed(req.seed),
        )
        res.method, res.mode, res.text = d.method, d.mode, d.text
        res.diagnoses = [cause_message(Cause, c) for c in d.diagnoses]
        res.correction = named_values(NamedValues, d.correction.parameters) if d.correction is not None else []
        res.correction_success_mean = d.correction.success_mean if d.correction is not None else math.nan

    def _record(self, req: Any, res: Any) -> None:
        record: dict[str, Any] = {
            "action": req.action,
            "context": context_of(req.context),
            "parameters": parameters_of(req.parameters),
            "success": bool(req.success),
            "source": "robot",
        }
        for key, value in (("object", req.object), ("severity", req.severity), ("robot_id", req.robot_id)):
            if value:
                record[key] = value
        if req.model:
            record["model_id"] = int(req.model) if req.model.strip().isdigit() else req.model
        (res.experience_id,) = self.client.record(record)

    def _learn(self, req: Any, res: Any) -> None:
        if not req.action:
            raise InputError("must name an action", field="action")
        model = self.client.learn(req.action, req.object or None, entropy_threshold=float(req.entropy_threshold) or None)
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
    threads: int = 4,
) -> int:
    """Run the node until SIGINT (or a ROS shutdown); ``ros_args`` are ``--ros-args ...`` to rclpy."""
    rclpy.init(args=["execplain", *ros_args])
    node = None
    try:
        node = ExecplainNode(server_url=server, api_key=api_key, timeout_s=timeout_s, retries=retries)
        executor = MultiThreadedExecutor(num_threads=threads)  # a slow learn does not hold up a sample
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
