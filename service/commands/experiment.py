"""``execplain experiment``: the paper's experiments in PyBullet (issue 4). PyBullet and the
simulation are imported inside the command so the CLI starts fast."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

SCENARIOS = ("drawer_handle", "fridge_handle", "pull_cup")


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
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
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..cli import CliError

    if args.train < 1:
        raise CliError(f"must be at least 1, got {args.train}", field="--train")
    if args.eval < 0:
        raise CliError(f"must be at least 0, got {args.eval}", field="--eval")
    if args.workers < 1:
        raise CliError(f"must be at least 1, got {args.workers}", field="--workers")
    if args.address is not None and args.executor != "ray":
        raise CliError("needs --executor ray", field="--address")
    from sim.experiment import format_table, run_experiment

    out = Path(args.out) if args.out else Path("runs") / f"{args.scenario}-{args.seed}"
    kwargs = {} if args.noise is None else {"noise": args.noise}
    result = run_experiment(
        args.scenario, n_train=args.train, n_eval=args.eval, seed=args.seed, workers=args.workers, out=out,
        progress=not args.no_progress, executor=args.executor, address=args.address, **kwargs,
    )
    print(format_table(result))
    print(f"\nwrote {out}/results.json, model.json, experiences.jsonl, evaluation.jsonl, episodes.jsonl and plots")
    sys.stdout.flush()
    return 0
