"""``execplain ros setup`` (build and install the interface package into the active virtual
environment) and ``execplain ros node`` (the ROS 2 node, a client of the REST service)."""

from __future__ import annotations

import argparse
import json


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

    d = ros.add_parser(
        "demo",
        help="a fleet's closed loop over ROS 2: simulated robots, each with a node in its own namespace, "
        "sample, execute, record and relearn one shared model; success reported per robot and per round",
    )
    d.add_argument("--robots", type=int, default=2, help="simulated robots, /robot1 .. /robotN (default 2)")
    d.add_argument("--episodes", type=int, default=5, help="episodes per robot with the shared model (default 5)")
    d.add_argument(
        "--explore", type=int, default=10, help="rounds of the training sampler before the first model, as in Algorithm 1 (default 10)"
    )
    d.add_argument("--scenario", default="drawer_handle", help="the scenario executed (default drawer_handle)")
    d.add_argument("--world", default="panda", help="the simulated world (default panda)")
    d.add_argument("--seed", type=int, default=0, help="scene seed (default 0)")
    d.add_argument("--learn-every", type=int, default=1, help="rounds between new model versions (default 1)")
    d.add_argument("--server", default=None, help="an execplain service's URL (default: start one on a temporary database)")
    d.add_argument("--json", default=None, help="also write the summary, every episode included, to this file")
    d.set_defaults(func=cmd_demo)


def cmd_setup(args: argparse.Namespace) -> int:
    from ..ros.build import setup_interfaces  # deferred: keeps `execplain` start-up light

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


def cmd_demo(args: argparse.Namespace) -> int:
    # optional: needs the ros extra and the built interface package
    from ..ros.demo import DemoSettings, run_demo
    from ..ros.fleet import format_summary

    settings = DemoSettings(
        robots=args.robots,
        episodes=args.episodes,
        explore=args.explore,
        scenario=args.scenario,
        world=args.world,
        seed=args.seed,
        server=args.server,
        learn_every=args.learn_every,
    )
    summary = run_demo(settings, say=lambda line: print(f"execplain ros demo: {line}", flush=True))
    print(format_summary(summary))
    if args.json:
        with open(args.json, "w") as out:
            json.dump(summary, out, indent=2)
    return 0
