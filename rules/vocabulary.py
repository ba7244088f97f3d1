"""The words execplain exchanges across module and process edges: a literal, a violation, a verdict.

One immutable type each, with one ``to_json`` (what the CLI, the Python API and the REST service
write) and one ``to_asp`` (what clingo reads and derives). A value is ``bool`` for a boolean
relation and the value name (``"short"``) for an ordinal one, everywhere; ASP spells booleans
``true``/``false``. Hot paths keep integer codes (:meth:`execplain.rules.spec.Relation.code_of`) and only
build these objects once per distinct qualitative state.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType
from typing import Any, NamedTuple

__all__ = ["Value", "Condition", "Violation", "Verdict", "value_to_asp", "value_from_asp", "literal_key"]

Value = bool | str  # a relation's value: bool (boolean relation) or the ordinal value's name


def value_to_asp(value: Value) -> str:
    """The ASP constant of a value: ``true``/``false`` for booleans, the name otherwise."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return value


def value_from_asp(constant: Value) -> Value:
    """The value of an ASP constant (inverse of :func:`value_to_asp`; a value passes unchanged)."""
    if isinstance(constant, bool):
        return constant
    return {"true": True, "false": False}.get(constant, constant)


def literal_key(relation: str, value: Value) -> str:
    """The short human key of ``relation = value``: ``above``, ``not above``, ``duration=short``."""
    v = value_from_asp(value)
    if v is True:
        return relation
    if v is False:
        return f"not {relation}"
    return f"{relation}={v}"


# NamedTuples: immutable and typed, and they unpack like the (relation, value) tuples they replace.
class Condition(NamedTuple):
    """A literal ``relation = value`` (a precondition, an observation, a repair)."""

    relation: str
    value: Value

    @classmethod
    def from_asp(cls, relation: str, constant: str) -> "Condition":
        return cls(relation, value_from_asp(constant))

    @property
    def key(self) -> str:
        return literal_key(self.relation, self.value)

    def to_json(self) -> dict[str, Any]:
        return {"relation": self.relation, "value": self.value}

    def to_asp(self) -> str:
        """The literal as ASP arguments, ``above,false`` (as in ``pre(M,above,false)``)."""
        return f"{self.relation},{value_to_asp(self.value)}"


class Violation(NamedTuple):
    """A precondition that does not hold: the value the model requires and the one observed."""

    relation: str
    expected: Value
    actual: Value

    @classmethod
    def from_asp(cls, relation: str, expected: str, actual: str) -> "Violation":
        return cls(relation, value_from_asp(expected), value_from_asp(actual))

    @property
    def key(self) -> str:
        """The literal that failed, as a human key (``not above``)."""
        return literal_key(self.relation, self.expected)

    @property
    def condition(self) -> Condition:
        return Condition(self.relation, self.expected)

    def to_json(self) -> dict[str, Any]:
        return {"relation": self.relation, "expected": self.expected, "actual": self.actual}

    def to_asp(self, candidate: int = 0) -> str:
        """The atom the checker derives, ``violated(0,above,false)``."""
        return f"violated({candidate},{self.relation},{value_to_asp(self.expected)})"


@dataclass(frozen=True)
class Verdict:
    """clingo's answer for one qualitative state (shared through the checker's cache, so immutable
    all the way down: ``observed`` is a read-only mapping relation -> value)."""

    accepted: bool
    mode: str
    observed: Mapping[str, Value]
    violated: tuple[Violation, ...]  # in the spec's relation order
    satisfied: tuple[Condition, ...]
    unlearned: bool = False
    malformed: bool = False
    inconsistent: tuple[int, ...] = ()  # axiom groups the state breaks

    def __post_init__(self) -> None:
        observed = MappingProxyType({r: value_from_asp(v) for r, v in self.observed.items()})
        object.__setattr__(self, "observed", observed)
        object.__setattr__(self, "violated", tuple(Violation(r, value_from_asp(e), value_from_asp(a)) for r, e, a in self.violated))
        object.__setattr__(self, "satisfied", tuple(Condition(r, value_from_asp(v)) for r, v in self.satisfied))
        object.__setattr__(self, "inconsistent", tuple(self.inconsistent))

    @cached_property
    def atoms(self) -> tuple[str, ...]:
        """The ``violated/3`` atoms clingo derived, aligned with ``violated``."""
        return tuple(v.to_asp() for v in self.violated)

    @cached_property  # read for every rejected candidate of a batch: built once per distinct state
    def reasons(self) -> tuple[str, ...]:
        """Short keys of why the state was rejected (``not above``, ``duration=short``, ``axiom 2``)."""
        out = [v.key for v in self.violated]
        if self.unlearned:
            out.append(f"mode {self.mode} not learned")
        if self.malformed:
            out.append("malformed state")
        out += [f"axiom {g}" for g in self.inconsistent]
        return tuple(out)

    def to_json(self) -> dict[str, Any]:
        return {
            "accepted": self.accepted,
            "mode": self.mode,
            "observed": dict(self.observed),
            "violated": [v.to_json() for v in self.violated],
            "satisfied": [c.to_json() for c in self.satisfied],
            "unlearned": self.unlearned,
            "malformed": self.malformed,
            "inconsistent": list(self.inconsistent),
        }
