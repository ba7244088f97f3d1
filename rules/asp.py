"""Emission of learned preconditions as an ASP program: model facts + the versioned checker.

The text is deterministic (fixed order, stable names) and is exactly what ``execplain rules``
prints, what the plain ``clingo`` command accepts, and what :mod:`reasoning.verify` grounds.
"""
from __future__ import annotations

from collections.abc import Mapping
from functools import cache
from importlib import resources

import numpy as np

from .learn import ModePreconditions
from .spec import ActionSpec, Relation
from .vocabulary import Value, value_from_asp, value_to_asp

__all__ = ["CHECKER_VERSION", "checker_encoding", "model_facts", "model_program", "state_facts", "asp_value", "json_value"]

CHECKER_VERSION = 1


def asp_value(relation: Relation, code: int) -> str:
    """The ASP constant for a value code: ``true``/``false`` or the ordinal value name."""
    return value_to_asp(relation.json_value(code))


def json_value(constant: str) -> Value:
    """The JSON value of an ASP value constant (inverse of :func:`asp_value`): true/false become bools."""
    return value_from_asp(constant)


@cache
def checker_encoding(version: int = CHECKER_VERSION) -> str:
    """The fixed checker encoding (``rules/lp/checker_v<version>.lp``)."""
    return (resources.files("rules") / "lp" / f"checker_v{version}.lp").read_text()


def model_facts(spec: ActionSpec, preconditions: Mapping[str, ModePreconditions], *, object_name: str | None = None,
                entropy_threshold: float | None = None) -> str:
    """Facts for the vocabulary, the learned literals per mode and the domain axioms."""
    lines = [
        "% ---- execplain model facts ----",
        f"% action {spec.name}" + (f", object {object_name}" if object_name else "")
        + (f", entropy threshold {entropy_threshold:g}" if entropy_threshold is not None else ""),
        f"action({spec.name}).",
    ]
    for mode in spec.modes:
        lines.append(f"mode({mode}).")
    for rel in spec.relations:
        values = " ".join(f"value({rel.name},{asp_value(rel, c)})." for c in range(len(rel.values)))
        lines.append(f"relation({rel.name}). {values}")
    for mode in spec.modes:
        mp = preconditions.get(mode)
        if mp is None or not mp.learned:
            lines.append(f"% mode {mode}: no successful experience, nothing learned")
            continue
        lines.append(f"% mode {mode}: {len(mp.preconditions)} preconditions from {mp.n_successes} successes of {mp.n_experiences} experiences")
        lines.append(f"learned({mode}).")
        for lit in mp.preconditions:
            lines.append(f"pre({mode},{lit.relation},{lit.asp_value()}).  % P={lit.probability:.3f} H={lit.entropy:.3f} support={lit.support}/{mp.n_successes}")
    for g, axiom in enumerate(spec.axioms, start=1):
        lits = " ".join(f"axiom({g},{spec.relations[r].name},{asp_value(spec.relations[r], v)})." for r, v in axiom.literals)
        lines.append(f"axiom_group({g},{axiom.kind}). {lits}")
    return "\n".join(lines) + "\n"


def model_program(spec: ActionSpec, preconditions: Mapping[str, ModePreconditions], *, object_name: str | None = None,
                  entropy_threshold: float | None = None) -> str:
    """The whole program: model facts followed by the checker encoding."""
    return model_facts(spec, preconditions, object_name=object_name, entropy_threshold=entropy_threshold) + "\n" + checker_encoding()


def state_facts(spec: ActionSpec, candidate: int, state: np.ndarray, mode: int) -> str:
    """A grounded state as facts for candidate id ``candidate`` (for the clingo command line)."""
    parts = [f"cand({candidate}).", f"in_mode({candidate},{spec.modes[int(mode)]})."]
    parts += [f"obs({candidate},{r.name},{asp_value(r, int(c))})." for r, c in zip(spec.relations, state)]
    return " ".join(parts) + "\n"
