"""Lifelong learning at scale: ``execplain update`` (a new model version from new experiences)
and ``execplain collect`` (simulated experiences, locally or on Ray)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from execplain.rules.experiences import read_jsonl_lines
from execplain.sim.runners import EXECUTORS
from execplain.sim.scenarios import DEFAULT_WORLD, SCENARIO_NAMES, WORLD_NAMES

from ._args import CliError, flag_names
from .core import load_model


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("update", help="a new model version from MODEL plus new experiences (no full refit unless F drifted)")
    p.add_argument("model", help="MODEL.json to update (left unchanged)")
    p.add_argument("experiences", help="JSONL file of new experiences")
    p.add_argument("--out", required=True, help="where to write the new MODEL.json")
    p.add_argument(
        "--refit",
        default="auto",
        choices=("auto", "never", "always"),
        help="refit F's hyperparameters: auto (on drift, where the model holds its data), never, always",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of any refit or new inducing points")
    p.set_defaults(func=cmd_update)

    p = sub.add_parser("collect", help="collect experiences in simulation (local processes or Ray tasks) into a JSONL file")
    p.add_argument("scenario", choices=SCENARIO_NAMES)
    p.add_argument("--episodes", type=int, required=True)
    p.add_argument(
        "--sampler",
        default="random",
        metavar="SAMPLER",
        help="random (Algorithm 1's training sampler, default), model (guided samples of --model) or "
        "active (each episode chosen from the ones before it, safe exploration)",
    )
    p.add_argument("--model", default=None, help="MODEL.json for --sampler model")
    p.add_argument("--executor", default="local", choices=EXECUTORS, help="local processes (default) or Ray tasks")
    p.add_argument("--address", default=None, help="Ray cluster address (default: start a local Ray)")
    p.add_argument("--workers", type=int, default=1, help="worker processes, or CPUs of a local Ray (default 1)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--world", default=DEFAULT_WORLD, choices=WORLD_NAMES, help=f"the simulated world (default {DEFAULT_WORLD})")
    p.add_argument("--out", required=True, help="JSONL file to write")
    p.set_defaults(func=cmd_collect)


def cmd_update(args: argparse.Namespace) -> int:
    from execplain.reasoning.update import update_model  # deferred: keeps `execplain` start-up light

    model = load_model(args.model)
    records = [rec for _, rec in read_jsonl_lines(args.experiences)]
    new = update_model(
        model,
        records,
        refit=args.refit,
        parent=str(args.model),
        random_state=args.seed,
        source={"file": str(args.experiences), "experiences": len(records)},
    )
    Path(args.out).write_text(json.dumps(new.to_json(), sort_keys=True) + "\n", encoding="utf-8")
    u = new.metadata["update"]
    print(
        f"model written to {args.out} ({u['n_experiences']} experiences, +{u['new_experiences']}, F {u['kind']}"
        f"{', hyperparameters refitted' if u['refit'] else ''})"
    )
    print(
        f"drift check: Brier {u['batch_brier']:.4f} on the new batch against {u['reference_brier']:.4f} ({u['reference']}), "
        f"threshold {u['threshold']:.4f}: {'DRIFT' if u['drift'] else 'no drift'}"
    )
    if u["refit_needed"]:
        print(
            "execplain: warning: F's hyperparameters drifted and this model does not hold its experiences; "
            "learn a new model from all of them (execplain learn)",
            file=sys.stderr,
        )
    elif u["refit_due"]:
        print(
            f"note: the data grew to {u['n_experiences']} from {u['n_at_hyperparameter_fit']} at the last hyperparameter fit; "
            "a refit is due",
            file=sys.stderr,
        )
    return 0


def cmd_collect(args: argparse.Namespace) -> int:
    if args.sampler == "model" and args.model is None:
        raise CliError("--sampler model needs --model MODEL.json", field="--model")
    # imported here: the learner (scipy, scikit-learn) loads only when experiences are collected, so the CLI starts fast
    from execplain.sim.collect import collect

    model = None
    if args.model is not None:
        model = load_model(args.model)
    with flag_names(
        model="--model",
        scenario="SCENARIO",
        episodes="--episodes",
        workers="--workers",
        sampler="--sampler",
        executor="--executor",
        address="--address",
        world="--world",
    ):
        got = collect(
            args.scenario,
            args.episodes,
            sampler=args.sampler,
            model=model,
            seed=args.seed,
            executor=args.executor,
            workers=args.workers,
            address=args.address,
            world=args.world,
        )
    experiences = got.experiences
    with open(args.out, "w", encoding="utf-8") as fh:
        for e in experiences:
            fh.write(json.dumps(e) + "\n")
    ok = sum(bool(e["success"]) for e in experiences)
    print(f"wrote {len(experiences)} experiences to {args.out} ({ok} successful)")
    if got.fallbacks:
        print(
            f"note: in {len(got.fallbacks)} of {len(experiences)} scenes the model found no sample; the training sampler's "
            f"parameters were used there (episodes {', '.join(map(str, got.fallbacks[:10]))}{', ...' if len(got.fallbacks) > 10 else ''})",
            file=sys.stderr,
        )
    return 0
