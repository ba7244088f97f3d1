"""``execplain experiment``: the paper's experiments in PyBullet (issue 4). PyBullet and the
simulation are imported inside the command so the CLI starts fast."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

SCENARIOS = ("drawer_handle", "fridge_handle", "pull_cup", "oven_handle", "cabinet_door_handle", "pull_mug", "pull_bowl")
NEW_OBJECTS = ("oven_handle", "cabinet_door_handle", "pull_mug", "pull_bowl")  # sim.scenes.NEW_SCENARIOS, without importing sim


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "experiment",
        help="reproduce the paper's experiment in simulation (Algorithm 1, then before / R- / R+ / guided evaluation)",
    )
    p.add_argument("scenario", choices=SCENARIOS)
    p.add_argument("--train", type=int, default=50, help="training episodes (default 50)")
    p.add_argument("--eval", type=int, default=50, help="evaluation episodes per method (default 50)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=1, help="worker processes, one PyBullet client each (default 1)")
    p.add_argument("--executor", default="local", choices=("local", "ray"), help="local processes (default) or Ray tasks (the ray extra)")
    p.add_argument("--address", default=None, help="Ray cluster address (default: a local Ray with --workers CPUs)")
    p.add_argument("--out", default=None, help="output folder (default runs/<scenario>-<seed>)")
    p.add_argument("--noise", type=float, default=None, help="fix F's noise term (default: learned from the data)")
    p.add_argument("--acquisition", choices=("random", "active"), default="random",
                   help="how training executions are chosen: random (the paper's, default) or active (safe exploration where F is least sure: its boundary for free actions, mean + std for constrained ones; sim/active.py)")
    p.add_argument("--curve-every", type=int, default=10,
                   help="learning curve: guided after every N training episodes (default 10; 0: none)")
    p.add_argument("--curve-eval", type=int, default=20,
                   help="evaluation scenes per learning-curve point (default 20, the first of the --eval scenes)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--transfer", action="store_true",
                   help="new objects only: also evaluate the model transferred from the paper's scenarios (learned in this run)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..cli import CliError

    if args.train < 1:
        raise CliError(f"must be at least 1, got {args.train}", field="--train")
    if args.eval < 0:
        raise CliError(f"must be at least 0, got {args.eval}", field="--eval")
    if args.workers < 1:
        raise CliError(f"must be at least 1, got {args.workers}", field="--workers")
    if args.curve_every < 0:
        raise CliError(f"must be at least 0, got {args.curve_every}", field="--curve-every")
    if args.curve_eval < 1:
        raise CliError(f"must be at least 1, got {args.curve_eval}", field="--curve-eval")
    if args.address is not None and args.executor != "ray":
        raise CliError("needs --executor ray", field="--address")
    from sim.experiment import format_table, run_experiment

    out = Path(args.out) if args.out else Path("runs") / f"{args.scenario}-{args.seed}"
    kwargs = {} if args.noise is None else {"noise": args.noise}
    if args.transfer:
        if args.scenario not in NEW_OBJECTS:
            raise CliError(f"transfer needs a new object ({', '.join(NEW_OBJECTS)}); {args.scenario} is a source", field="--transfer")
        from sim.transfer_experiment import format_transfer, run_transfer_experiment

        result, transferred = run_transfer_experiment(args.scenario, n_train=args.train, n_eval=args.eval, seed=args.seed,
                                                      workers=args.workers, out=out, progress=not args.no_progress, **kwargs)
        print(format_table(result))
        print()
        print(format_transfer(result, transferred))
        print(f"\nwrote {out}/results.json (with \"transfer\"), model.json, transfer_model.json, transfer.jsonl and the others")
        sys.stdout.flush()
        return 0
    result = run_experiment(
        args.scenario, n_train=args.train, n_eval=args.eval, seed=args.seed, workers=args.workers, out=out,
        progress=not args.no_progress, acquisition=args.acquisition, curve_block=args.curve_every or None,
        curve_eval=args.curve_eval, executor=args.executor, address=args.address, **kwargs,
    )
    print(format_table(result))
    print(f"\nwrote {out}/results.json, model.json, experiences.jsonl, evaluation.jsonl, episodes.jsonl and plots")
    sys.stdout.flush()
    return 0
