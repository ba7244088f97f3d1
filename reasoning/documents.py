"""Model documents: the JSON form of a model's parts (never pickle) and reading/writing files.

A model document is ``{"format": "execplain.model", "schema_version": 1, ...}``; the learned
preconditions are stored per mode with their statistics, the success model by
:meth:`execplain.reasoning.success.SuccessModel.to_json`. Files are UTF-8 JSON with sorted keys, so the
same model gives the same bytes.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from execplain.rules.errors import ModelFormatError
from execplain.rules.learn import Literal, ModePreconditions, RelationStatistics, each_mode
from execplain.rules.spec import ActionSpec

__all__ = [
    "MODEL_FORMAT",
    "MODEL_SCHEMA_VERSION",
    "check_header",
    "preconditions_to_json",
    "preconditions_from_json",
    "read_document",
    "write_document",
]

MODEL_FORMAT = "execplain.model"
MODEL_SCHEMA_VERSION = 1


def check_header(doc: Any) -> None:
    """Raise ModelFormatError unless ``doc`` is a model document of the schema this code reads."""
    if not isinstance(doc, Mapping) or doc.get("format") != MODEL_FORMAT:
        raise ModelFormatError(f"not an execplain model (format must be {MODEL_FORMAT!r})", field="format")
    if doc.get("schema_version") != MODEL_SCHEMA_VERSION:
        raise ModelFormatError(
            f"unsupported schema_version {doc.get('schema_version')!r}; this execplain reads {MODEL_SCHEMA_VERSION}", field="schema_version"
        )


def preconditions_to_json(spec: ActionSpec, preconditions: Mapping[str, ModePreconditions]) -> dict[str, Any]:
    """The ``modes`` part of a model document: per mode, the literals and every relation's statistics."""
    return {
        mp.mode: {
            "learned": mp.learned,
            "n_experiences": mp.n_experiences,
            "n_successes": mp.n_successes,
            "preconditions": [lit.to_json() for lit in mp.preconditions],
            "statistics": [{"relation": s.relation, "distribution": s.distribution, "entropy": s.entropy} for s in mp.statistics],
        }
        for mp in each_mode(spec, preconditions)
    }


def preconditions_from_json(spec: ActionSpec, modes: Mapping[str, Any]) -> dict[str, ModePreconditions]:
    """Inverse of :func:`preconditions_to_json`; literal values are checked against the spec."""
    out: dict[str, ModePreconditions] = {}
    for mode in spec.modes:
        m = modes[mode]
        lits = tuple(
            Literal(p["relation"], p["value"], float(p["probability"]), float(p["entropy"]), int(p.get("support", 0)))
            for p in m["preconditions"]
        )
        for lit in lits:
            spec.relations[spec.relation_index(lit.relation)].code_of(lit.value)
        stats = tuple(RelationStatistics(s["relation"], dict(s["distribution"]), float(s["entropy"])) for s in m.get("statistics", []))
        out[mode] = ModePreconditions(mode, int(m["n_experiences"]), int(m["n_successes"]), lits, stats)
    return out


def read_document(path: str | Path) -> dict[str, Any]:
    """A JSON document from a file; malformed JSON raises ModelFormatError naming file and line."""
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ModelFormatError(f"{path}: invalid JSON at line {exc.lineno}: {exc.msg}") from None
    except UnicodeDecodeError as exc:
        raise ModelFormatError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    if not isinstance(doc, dict):
        raise ModelFormatError(f"{path}: expected a JSON object")
    return doc


def write_document(path: str | Path, doc: Mapping[str, Any]) -> None:
    """Write a JSON document deterministically (sorted keys, one-space indent, trailing newline),
    creating missing parent folders."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n", encoding="utf-8")
