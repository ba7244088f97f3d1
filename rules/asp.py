"""Emission of learned preconditions as an ASP program: model facts + the versioned checker.

The text is deterministic (fixed order, stable names) and is exactly what ``execplain rules``
prints, what the plain ``clingo`` command accepts, and what :mod:`execplain.reasoning.verify` grounds.
:class:`AspWriter` writes it; the module functions are the writer's one-call forms.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import cache
from importlib import resources

import numpy as np

from .errors import ExportError
from .learn import ModePreconditions, each_mode
from .names import quoted
from .spec import ActionSpec, Relation
from .spec_types import ASP_KEYWORDS, ASP_NAME
from .vocabulary import Condition, Value, value_from_asp, value_to_asp

__all__ = [
    "CHECKER_VERSION",
    "ASP_KEYWORDS",
    "AspWriter",
    "checker_encoding",
    "model_facts",
    "model_program",
    "state_facts",
    "asp_value",
    "json_value",
]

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
    return (resources.files("execplain.rules") / "lp" / f"checker_v{version}.lp").read_text()


class AspWriter:
    """Writes one learned model (spec + R) as ASP facts, the whole program, or a state's facts.

    Spec names are already ASP constants (validated by :mod:`execplain.rules.spec`); the writer checks them
    again and refuses one that is not a constant, or that gringo would read as a keyword
    (ExportError naming it), rather than emit a program that does not parse or says something
    else. Free text (the object's name) only appears in comments, quoted (:func:`execplain.rules.names.quoted`):
    no input can end the comment line.
    """

    def __init__(
        self,
        spec: ActionSpec,
        preconditions: Mapping[str, ModePreconditions],
        *,
        object_name: str | None = None,
        entropy_threshold: float | None = None,
    ) -> None:
        self.spec = spec
        self.preconditions = preconditions
        self.object_name = object_name
        self.entropy_threshold = entropy_threshold
        names = [
            ("action", spec.name),
            *(("mode", m) for m in spec.modes),
            *(("relation", r.name) for r in spec.relations),
            *((f"value of {r.name}", v) for r in spec.relations if not r.is_boolean for v in r.values),
        ]
        for what, name in names:
            if not isinstance(name, str) or ASP_NAME.match(name) is None:
                raise ExportError(f"{what} {quoted(str(name)[:40])} is not an ASP constant and cannot be written", field=what.split()[0])
            if name in ASP_KEYWORDS:
                raise ExportError(f"{what} {name!r} is an ASP keyword and cannot be written as a constant", field=what.split()[0])

    def facts(self) -> str:
        """Facts for the vocabulary, the learned literals per mode and the domain axioms."""
        spec = self.spec
        lines = [
            "% ---- execplain model facts ----",
            f"% action {spec.name}"
            + (f", object {quoted(self.object_name)}" if self.object_name else "")
            + (f", entropy threshold {self.entropy_threshold:g}" if self.entropy_threshold is not None else ""),
            f"action({spec.name}).",
        ]
        lines += [f"mode({mode})." for mode in spec.modes]
        for rel in spec.relations:
            values = " ".join(f"value({rel.name},{asp_value(rel, c)})." for c in range(len(rel.values)))
            lines.append(f"relation({rel.name}). {values}")
        for mp in each_mode(spec, self.preconditions):
            if not mp.learned:
                lines.append(f"% mode {mp.mode}: no successful experience, nothing learned")
                continue
            lines.append(
                f"% mode {mp.mode}: {len(mp.preconditions)} preconditions from {mp.n_successes} successes of {mp.n_experiences} experiences"
            )
            lines.append(f"learned({mp.mode}).")
            lines += [
                f"pre({mp.mode},{lit.condition.to_asp()}).  % P={lit.probability:.3f} H={lit.entropy:.3f} support={lit.support}/{mp.n_successes}"
                for lit in mp.preconditions
            ]
        for g, axiom in enumerate(spec.axioms, start=1):
            lits = " ".join(f"axiom({g},{self._condition(r, v).to_asp()})." for r, v in axiom.literals)
            lines.append(f"axiom_group({g},{axiom.kind}). {lits}")
        return "\n".join(lines) + "\n"

    def program(self) -> str:
        """The whole program: model facts followed by the checker encoding."""
        return self.facts() + "\n" + checker_encoding()

    def state(self, candidate: int, state: np.ndarray, mode: int) -> str:
        """A grounded state as facts for candidate id ``candidate`` (for the clingo command line)."""
        return state_facts(self.spec, candidate, state, mode)

    def _condition(self, relation: int, code: int) -> Condition:
        rel = self.spec.relations[relation]
        return Condition(rel.name, rel.json_value(code))


def model_facts(
    spec: ActionSpec,
    preconditions: Mapping[str, ModePreconditions],
    *,
    object_name: str | None = None,
    entropy_threshold: float | None = None,
) -> str:
    """Facts for the vocabulary, the learned literals per mode and the domain axioms."""
    return AspWriter(spec, preconditions, object_name=object_name, entropy_threshold=entropy_threshold).facts()


def model_program(
    spec: ActionSpec,
    preconditions: Mapping[str, ModePreconditions],
    *,
    object_name: str | None = None,
    entropy_threshold: float | None = None,
) -> str:
    """The whole program: model facts followed by the checker encoding."""
    return AspWriter(spec, preconditions, object_name=object_name, entropy_threshold=entropy_threshold).program()


def state_facts(spec: ActionSpec, candidate: int, state: np.ndarray, mode: int) -> str:
    """A grounded state as facts for candidate id ``candidate`` (for the clingo command line)."""
    parts = [f"cand({candidate}).", f"in_mode({candidate},{spec.modes[int(mode)]})."]
    parts += [f"obs({candidate},{Condition(r.name, r.json_value(int(c))).to_asp()})." for r, c in zip(spec.relations, state)]
    return " ".join(parts) + "\n"
