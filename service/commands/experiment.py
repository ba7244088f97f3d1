"""``execplain experiment``: the paper's experiments in PyBullet. The choices are the scenario
registry's (sim.scenarios); the simulation checks every value and names the argument, which the
CLI prints as its flag. PyBullet itself starts only when an episode runs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from execplain.sim.protocol import ACQUISITIONS
from execplain.sim.runners import EXECUTORS
from execplain.sim.scenarios import DEFAULT_WORLD, SCENARIO_NAMES, WORLD_NAMES

from ._args import flag_names

# the simulation's argument names -> this command's flags
FLAGS = {
    "n_train": "--train",
    "n_eval": "--eval",
    "workers": "--workers",
    "curve_block": "--curve-every",
    "curve_eval": "--curve-eval",
    "executor": "--executor",
    "address": "--address",
    "world": "--world",
    "scenario": "SCENARIO",
    "acquisition": "--acquisition",
    "noise": "--noise",
    "algorithm2_f": "--algorithm2-f",
}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "experiment",
        help="reproduce the paper's experiment in simulation (Algorithm 1, then before / R- / R+ / guided evaluation)",
    )
    p.add_argument("scenario", choices=SCENARIO_NAMES)
    p.add_argument("--train", type=int, default=50, help="training episodes (default 50)")
    p.add_argument("--eval", type=int, default=50, help="evaluation episodes per method (default 50)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=1, help="worker processes, one PyBullet client each (default 1)")
    p.add_argument("--executor", default="local", choices=EXECUTORS, help="local processes (default) or Ray tasks (the ray extra)")
    p.add_argument("--world", default=DEFAULT_WORLD, choices=WORLD_NAMES, help=f"the simulated world (default {DEFAULT_WORLD})")
    p.add_argument("--address", default=None, help="Ray cluster address (default: a local Ray with --workers CPUs)")
    p.add_argument("--out", default=None, help="output folder (default runs/<scenario>-<seed>)")
    p.add_argument("--noise", type=float, default=None, help="fix F's noise term (default: learned from the data)")
    p.add_argument(
        "--acquisition",
        choices=ACQUISITIONS,
        default="random",
        help="how training executions are chosen: random (the paper's, default) or active (safe exploration where F is least sure: its boundary for free actions, mean + std for constrained ones; sim/active.py)",
    )
    p.add_argument(
        "--curve-every", type=int, default=10, help="learning curve: guided after every N training episodes (default 10; 0: none)"
    )
    p.add_argument(
        "--curve-eval", type=int, default=20, help="evaluation scenes per learning-curve point (default 20, the first of the --eval scenes)"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--algorithm2-f",
        choices=("paper", "execplain"),
        default="paper",
        help="the F of the R- and R+ columns (the paper's Algorithm 2): the authors' regressor fitted on the same training "
        "experiences (default), or execplain's learned F, which guided uses",
    )
    p.add_argument(
        "--transfer",
        action="store_true",
        help="also evaluate the model transferred from the scenario's transfer sources (learned in this run; no learning curve)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # imported here: the learner (scipy, scikit-learn) loads only when an experiment runs, so the CLI starts fast
    from execplain.sim.experiment import ExperimentSettings, format_table, run_experiment
    from execplain.sim.transfer_experiment import (
        format_transfer,
        run_transfer_experiment,
    )

    out = Path(args.out) if args.out else Path("runs") / f"{args.scenario}-{args.seed}"
    with flag_names(**FLAGS):
        settings = ExperimentSettings(
            n_train=args.train,
            n_eval=args.eval,
            seed=args.seed,
            noise=args.noise,
            acquisition=args.acquisition,
            curve_block=None if args.transfer else args.curve_every or None,  # a transfer run draws no curve
            curve_eval=args.curve_eval,
            world=args.world,
            algorithm2_f=args.algorithm2_f,
            executor=args.executor,
            workers=args.workers,
            address=args.address,
        )
        if args.transfer:
            result, transferred = run_transfer_experiment(args.scenario, settings, out=out, progress=not args.no_progress)
        else:
            result = run_experiment(args.scenario, settings, out=out, progress=not args.no_progress)
    print(format_table(result))
    if args.transfer:
        print()
        print(format_transfer(result, transferred))
        print(f'\nwrote {out}/results.json (with "transfer"), model.json, transfer_model.json, transfer.jsonl and the others')
    else:
        print(f"\nwrote {out}/results.json, model.json, experiences.jsonl, evaluation.jsonl, episodes.jsonl and plots")
    sys.stdout.flush()
    return 0
