"""Explanation commands: ``explain``, ``diagnose``, ``export`` (public contract)."""

from __future__ import annotations

import argparse
import json
import sys

from ..cli import CliError, flag_names, json_argument
from .core import load_model


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("explain", help="why a parameterisation is accepted or rejected, with a verified fix")
    p.add_argument("model")
    p.add_argument("--context", required=True)
    p.add_argument("--parameters", required=True)
    p.add_argument("--tau", type=float, default=0.5, help="the success F must predict for guided sampling (default 0.5)")
    p.add_argument(
        "--max-severe-risk",
        type=float,
        default=0.25,
        help="not accepted where the severity model's risk exceeds this (default guided's 0.25; 1: no bound)",
    )
    p.add_argument("--json", action="store_true", help="print the explanation object as JSON")
    p.set_defaults(func=cmd_explain)

    p = sub.add_parser("diagnose", help="diagnose a failed execution and propose a correction")
    p.add_argument("model")
    p.add_argument("--context", required=True)
    p.add_argument("--parameters", required=True)
    p.add_argument(
        "--outcome",
        default=None,
        help='what the teacher saw of the failure, e.g. \'{"success": false, "severity": "severe"}\' (keys success: false, severity: none|failure|severe)',
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_diagnose)

    p = sub.add_parser("export", help="export the learned rules as ASP, PDDL or text")
    p.add_argument("model")
    p.add_argument("--format", choices=["asp", "pddl", "text"], default="text")
    p.set_defaults(func=cmd_export)


def cmd_explain(args: argparse.Namespace) -> int:
    from execplain.reasoning.explain import explain  # deferred: keeps `execplain` start-up light (~365 ms)

    model = load_model(args.model)
    with flag_names(tau="--tau", max_severe_risk="--max-severe-risk"):
        e = explain(
            model,
            json_argument(args.context, "--context"),
            json_argument(args.parameters, "--parameters"),
            tau=args.tau,
            max_severe_risk=args.max_severe_risk,
        )
    print(json.dumps(e.to_json()) if args.json else e.text)
    return 0


def cmd_diagnose(args: argparse.Namespace) -> int:
    from execplain.reasoning.diagnose import diagnose  # deferred: keeps `execplain` start-up light (~349 ms)

    model = load_model(args.model)
    outcome = None if args.outcome is None else json_argument(args.outcome, "--outcome")
    if outcome is not None and not isinstance(outcome, dict):
        raise CliError("expected a JSON object", field="--outcome")
    r = diagnose(
        model, json_argument(args.context, "--context"), json_argument(args.parameters, "--parameters"), seed=args.seed, outcome=outcome
    )
    print(json.dumps(r.to_json()) if args.json else r.text)
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from execplain.reasoning.export import export  # deferred: keeps `execplain` start-up light (~321 ms)

    sys.stdout.write(export(load_model(args.model), args.format))
    return 0
