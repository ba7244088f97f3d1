"""Core commands: ``learn``, ``rules``, ``sample``, ``check`` (public contract)."""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from typing import TYPE_CHECKING, Any

from execplain.rules.errors import ExperienceError
from execplain.rules.experiences import read_jsonl_lines
from execplain.rules.learn import DEFAULT_ENTROPY_THRESHOLD
from execplain.rules.spec import load_action

from ..cli import CliError, flag_names, json_argument

if TYPE_CHECKING:
    from execplain.reasoning.model import ExecutionModel


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("learn", help="learn an execution model from a JSONL file of experiences")
    p.add_argument("experiences", help="JSONL file, one experience per line")
    p.add_argument(
        "--action",
        required=True,
        help="action name (shipped or in $EXECPLAIN_ACTIONS_PATH); learn only from the file's experiences of this action",
    )
    p.add_argument("--object", default=None, help="learn only from experiences with this object")
    p.add_argument("--out", required=True, help="where to write MODEL.json")
    p.add_argument("--entropy-threshold", type=float, default=DEFAULT_ENTROPY_THRESHOLD, help="delta of eq. (2) (default %(default)s)")
    p.add_argument(
        "--noise",
        type=float,
        default=None,
        help="fix F's noise term (variance added to the kernel diagonal); default: learned from the data",
    )
    p.add_argument("--seed", type=int, default=0, help="random_state of the GP fit: same experiences and seed, same model (default 0)")
    p.add_argument(
        "--max-exact", type=int, default=None, help="F is the exact GP up to this many experiences, a sparse GP above (default 2000)"
    )
    p.add_argument(
        "--paper-gp",
        action="store_true",
        help="fit the authors' F instead of execplain's (their kernel C(1.0,(0.1,100))*RBF(1.0,(1e-2,1e2)), alpha 1e-10, "
        "one length scale): Algorithm 2 (--method r_plus|r_minus) as published",
    )
    p.set_defaults(func=cmd_learn)

    p = sub.add_parser("rules", help="print a model's ASP program (facts + checker encoding)")
    p.add_argument("model")
    p.set_defaults(func=cmd_rules)

    p = sub.add_parser("sample", help="sample execution parameters by Algorithm 2")
    p.add_argument("model")
    p.add_argument("--context", required=True, help="context JSON object")
    p.add_argument("--count", type=int, default=1)
    p.add_argument(
        "--method",
        default=None,
        metavar="guided|r_plus|r_minus",
        help="guided (default: verified by clingo and F >= tau at the sample itself), r_plus (the paper's Algorithm 2) "
        "or r_minus (Algorithm 2 without verification)",
    )
    p.add_argument("--tau", type=float, default=0.5, help="minimum predicted success of x_hat and, for guided, of the sample (default 0.5)")
    p.add_argument("--no-verify", action="store_true", help="the same as --method r_minus (the paper's R- variant)")
    p.add_argument(
        "--robust-step",
        type=float,
        default=None,
        metavar="L",
        help="guided: rank by F's worst mean within L length scales along each parameter (default 0.5; 0: F at the candidate alone)",
    )
    p.add_argument(
        "--beyond-data",
        action="store_true",
        help="guided: let candidates outside the range the robot tried compete (with --robust-step 0: the first guided)",
    )
    p.add_argument(
        "--max-severe-risk",
        type=float,
        default=None,
        help="refuse candidates whose severe risk under the model's severity model exceeds this "
        "(default: guided 0.25, r_plus/r_minus none; 1: no bound)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--trace",
        metavar="FILE",
        default=None,
        help="write the rejected candidates (id, parameters, rejecting literals) and a summary to FILE as JSONL",
    )
    p.set_defaults(func=cmd_sample)

    p = sub.add_parser("check", help="check parameters against a model's preconditions with clingo")
    p.add_argument("model")
    p.add_argument("--context", required=True)
    p.add_argument("--parameters", required=True)
    p.set_defaults(func=cmd_check)


def load_model(path: str) -> ExecutionModel:
    """Read MODEL.json into an ExecutionModel with one clear error on failure."""
    from execplain.reasoning.model import ExecutionModel  # deferred: keeps `execplain` start-up light (~286 ms)

    return ExecutionModel.load(path)


def _finite(value: float, name: str) -> float:
    if not math.isfinite(value):
        raise CliError("must be finite", field=name)
    return value


def cmd_learn(args: argparse.Namespace) -> int:
    from execplain.reasoning.model import learn_model  # deferred: keeps `execplain` start-up light (~381 ms)

    spec = load_action(args.action)
    # a file may hold several actions (the seed data does): keep this one's, and records without a valid action name,
    # so that learning names their line
    lines = read_jsonl_lines(args.experiences)
    numbered = [(n, rec) for n, rec in lines if not isinstance(rec.get("action"), str) or rec["action"] == args.action]
    if lines and not numbered:  # an empty file is the learner's "no experiences"
        raise CliError(f"no experience of action {args.action!r} in {args.experiences}", field="--action")
    records = [rec for _, rec in numbered]
    settings: dict[str, Any] = {}  # only what was given: the library keeps its own defaults
    if args.noise is not None:
        from execplain.reasoning.success import NOISE_MIN  # deferred: keeps `execplain` start-up light (~354 ms)

        if _finite(args.noise, "--noise") < NOISE_MIN:
            raise CliError(
                f"must be at least {NOISE_MIN:g} (scikit-learn's jitter: less cannot factor repeated experiences)", field="--noise"
            )
        settings["noise"] = args.noise
    if not 0 <= args.seed < 2**32:
        raise CliError("must be in [0, 2**32)", field="--seed")
    if args.max_exact is not None:
        if args.max_exact < 1:
            raise CliError("must be at least 1", field="--max-exact")
        settings["max_exact"] = args.max_exact
    if args.paper_gp:
        if settings:
            raise CliError("the paper's F has its own alpha and is always exact: leave --noise and --max-exact unset", field="--paper-gp")
        settings["paper_gp"] = True
    try:
        with flag_names(object="--object", entropy_threshold="--entropy-threshold", paper_gp="--paper-gp"):
            model = learn_model(
                spec,
                records,
                args.object,
                entropy_threshold=_finite(args.entropy_threshold, "--entropy-threshold"),
                **settings,
                metadata={"source_file": str(args.experiences)},
                random_state=args.seed,
            )
    except ExperienceError as exc:  # name the file's line, not the record's index
        m = re.match(r"experiences\[(\d+)\]\.?", exc.field or "")
        if m is None:
            raise
        rest = exc.field[m.end() :]  # type: ignore[index]
        raise ExperienceError(
            exc.message, field=f"{args.experiences}:{numbered[int(m.group(1))][0]}" + (f": {rest}" if rest else "")
        ) from None
    model.save(args.out)
    print(model.describe())
    print(f"model written to {args.out} ({model.success_model.n_train} experiences, F {model.success_model.kind})")
    return 0


def cmd_rules(args: argparse.Namespace) -> int:
    sys.stdout.write(load_model(args.model).program)
    return 0


def cmd_sample(args: argparse.Namespace) -> int:
    # deferred: keeps `execplain` start-up light (~372 ms)
    from execplain.reasoning.sample import sample_parameters
    from execplain.reasoning.samplers import sampler_for

    model = load_model(args.model)
    context = json_argument(args.context, "--context")
    with flag_names(
        tau="--tau",
        count="--count",
        method="--method",
        verify="--no-verify",
        robust_step="--robust-step",
        within_data="--beyond-data",
        max_severe_risk="--max-severe-risk",
    ):
        sampler = sampler_for(
            args.method,
            verify=False if args.no_verify else None,
            tau=args.tau,
            robust_step=args.robust_step,
            within_data=False if args.beyond_data else None,
            max_severe_risk=args.max_severe_risk,
        )
        result = sample_parameters(model, context, sampler, count=args.count, seed=args.seed, trace=args.trace is not None)
    if args.trace is not None:
        with open(args.trace, "w", encoding="utf-8") as fh:
            for r in result.rejections:
                row = r.to_json()
                if row["success"] is not None:
                    row["success"]["tau"] = result.tau
                fh.write(json.dumps(row) + "\n")
            summary = {k: v for k, v in result.summary().items() if k not in ("tau", "verified", "mode")}
            fh.write(json.dumps({"summary": summary}) + "\n")
    for s in result.samples:
        print(
            json.dumps(
                {
                    "parameters": s.parameters,
                    "mode": s.mode,
                    "success_mean": s.success_mean,
                    "success_std": s.success_std,
                    "severe_risk": s.severe_risk,
                    "method": result.method,
                }
            )
        )
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    model = load_model(args.model)
    result = model.check(json_argument(args.context, "--context"), json_argument(args.parameters, "--parameters"))
    print(json.dumps(result.to_json()))
    return 0
