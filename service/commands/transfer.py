"""``execplain transfer``: a model for an object never seen, transferred from a related object's
model by the ontology (the authors' IROS 2021 follow-up)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from execplain.rules.spec import load_action

from ._args import CliError, json_argument
from .core import load_model


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("transfer", help="transfer the model of the most suitable related object to an object without one")
    p.add_argument("--action", required=True, help="action name")
    p.add_argument("--object", required=True, help="the new object, e.g. oven_handle (its class: OvenHandle, or an rdfs:label)")
    p.add_argument("--models", required=True, help="folder of model JSON files (the candidates)")
    p.add_argument("--out", required=True, help='where to write the transferred MODEL.json (with a "transfer" section)')
    p.add_argument(
        "--ontology",
        action="append",
        default=[],
        metavar="FILE",
        help="extra Turtle file merged with the shipped ontology and $EXECPLAIN_ONTOLOGY (repeatable)",
    )
    p.add_argument(
        "--outcomes",
        default=None,
        metavar="JSON",
        help='executions on the new object so far, per source object: {"drawer_handle": [successes, failures], ...}',
    )
    p.add_argument("--min-similarity", type=float, default=None, help="least Wu-Palmer similarity of a candidate (default 0.5)")
    p.set_defaults(func=cmd_transfer)


def cmd_transfer(args: argparse.Namespace) -> int:
    # deferred: keeps `execplain` start-up light
    from execplain.reasoning.transfer import DEFAULT_MIN_SIMILARITY, transfer_model
    from execplain.rules.ontology import load_ontology

    load_action(args.action)  # an unknown action is named as such, before any model is read
    folder = Path(args.models)
    if not folder.is_dir():
        raise CliError(f"{folder} is not a folder of model files", field="--models")
    models = {path.name: load_model(str(path)) for path in sorted(folder.glob("*.json"))}
    outcomes = None
    if args.outcomes is not None:
        outcomes = json_argument(args.outcomes, "--outcomes")
        if not isinstance(outcomes, dict):
            raise CliError('expected {"source_object": [successes, failures], ...}', field="--outcomes")
    min_sim = DEFAULT_MIN_SIMILARITY if args.min_similarity is None else args.min_similarity
    if not 0.0 <= min_sim <= 1.0:
        raise CliError(f"must be in [0, 1], got {min_sim}", field="--min-similarity")
    model = transfer_model(
        args.action, args.object, models, ontology=load_ontology(args.ontology), outcomes=outcomes, min_similarity=min_sim
    )
    doc = model.to_json()
    doc["transfer"] = model.metadata["transfer"]
    Path(args.out).write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(doc["transfer"]["explanation"])
    print(f"model written to {args.out}")
    return 0
