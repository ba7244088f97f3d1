"""``execplain ros setup`` (build and install the interface package into the active virtual
environment) and ``execplain ros node`` (the ROS 2 node, a client of the REST service)."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("ros", help="ROS 2: build the interface package (setup), run the node (node)")
    ros = p.add_subparsers(dest="ros_command", required=True, metavar="COMMAND")

    s = ros.add_parser(
        "setup",
        help="build execplain_interfaces with cmake and ninja against the ROS 2 wheels "
        "and install it into the active virtual environment (idempotent)",
    )
    s.add_argument("--force", action="store_true", help="rebuild even when the installed package is up to date")
    s.add_argument("--jobs", type=int, default=None, help="parallel build jobs (default: the cores this process may use)")
    s.set_defaults(func=cmd_setup)

    n = ros.add_parser(
        "node",
        help="run the ROS 2 node 'execplain' (services execplain/sample, explain, diagnose, record, learn, under the node's namespace)",
    )
    n.add_argument("--server", default=None, help="the REST service's base URL (ROS parameter server_url; default http://127.0.0.1:8000)")
    n.add_argument("--api-key", default=None, help="the service's API key (ROS parameter api_key)")
    n.add_argument(
        "--deadline", type=float, default=None, help="seconds a call may take, every retry included (ROS parameter deadline_s; default 10)"
    )
    n.add_argument("--timeout", type=float, default=None, help="seconds per HTTP attempt (ROS parameter timeout_s; default 5)")
    n.add_argument("--retries", type=int, default=None, help="retries per call (ROS parameter retries; default 4)")
    n.add_argument(
        "--ros-args",
        dest="ros_args",
        nargs=argparse.REMAINDER,
        default=None,
        help="the rest goes to rclpy (-p server_url:=URL, --params-file FILE, -r __ns:=/robot1), as launch files pass it",
    )
    n.set_defaults(func=cmd_node)


def cmd_setup(args: argparse.Namespace) -> int:
    from ..ros.build import setup_interfaces  # deferred: keeps `execplain` start-up light (~21 ms)

    report = setup_interfaces(force=args.force, jobs=args.jobs, say=lambda line: print(f"execplain ros setup: {line}", flush=True))
    print(f"execplain ros setup: done in {report.seconds:.1f} s ({'built' if report.built else 'nothing to build'})")
    return 0


def cmd_node(args: argparse.Namespace) -> int:
    from ..ros.node import main  # optional: needs the ros extra (rclpy) and the built interface package

    return main(
        server=args.server,
        api_key=args.api_key,
        timeout_s=args.timeout,
        retries=args.retries,
        deadline_s=args.deadline,
        ros_args=["--ros-args", *args.ros_args] if args.ros_args is not None else [],
    )
