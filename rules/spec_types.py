"""The frozen dataclasses an action spec is validated into (see :mod:`execplain.rules.spec` for loading and
:mod:`execplain.rules.spec_check` for validation): context fields, parameters, features, relations, the
mode relation, axioms and the spec itself."""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Literal

import numpy as np

from .errors import SpecError
from .expressions import Expression

__all__ = ["ActionSpec", "Axiom", "ContextField", "Feature", "Parameter", "Relation", "ModeRelation", "SPEC_SCHEMA", "DEFAULT_MODE"]

SPEC_SCHEMA = "execplain.action/1"
# a clingo constant of at most 64 characters: what action, relation and value names must be
# (\A...\Z, not ^...$: "$" would also match before a trailing newline)
ASP_NAME = re.compile(r"\A[a-z][a-zA-Z0-9_]{0,63}\Z")
# identifiers gringo reads as keywords, not constants (directives start with '#', so cannot clash)
ASP_KEYWORDS = frozenset({"not"})
DEFAULT_MODE = "default"


@dataclass(frozen=True)
class ContextField:
    """A named context vector (``size`` numbers) the robot observed, e.g. a bounding-box corner."""

    name: str
    size: int
    unit: str
    description: str = ""


@dataclass(frozen=True)
class Parameter:
    """A free action parameter with its unit and hard bounds [low, high].

    ``relative_to`` (min field, max field, axis): the value is in units of that context box's half
    extent along the axis (metres = value * (max[axis] - min[axis]) / 2), so it moves across sizes."""

    name: str
    unit: str
    low: float
    high: float
    description: str = ""
    relative_to: tuple[str, str, int] | None = None


@dataclass(frozen=True)
class Feature:
    """One dimension of the GP input x = g(E): a parameter itself (``parameter``), or an
    expression (``expr``) over the context, the parameters and the definitions; ``parameters``
    names the parameters an expression depends on (none: a constraint, fixed by the context)."""

    name: str
    parameter: str | None
    expr: Expression | None
    unit: str = ""
    parameters: tuple[str, ...] = ()

    @property
    def is_constraint(self) -> bool:
        return self.parameter is None and not self.parameters

    @property
    def is_mixed(self) -> bool:
        """An expression that moves with the parameters (e.g. a duration's offset from distance / speed)."""
        return self.parameter is None and bool(self.parameters)

    @property
    def source(self) -> str:
        """The feature as an expression: the parameter's name, or the expression's text."""
        return self.parameter if self.parameter is not None else self.expr.source  # type: ignore[union-attr]


@dataclass(frozen=True)
class Relation:
    """A qualitative relation: boolean (``op`` against ``threshold``) or ordinal (``cuts`` -> ``values``).

    The integer code of a boolean relation is 1 for true and 0 for false; that of an ordinal one
    is the index of its value, ``searchsorted(cuts, q, side="right")`` (eq. 10: short iff t < t_tau).
    """

    name: str
    expr: Expression
    values: tuple[str, ...]
    op: str | None
    threshold: float | None
    cuts: tuple[float, ...]
    quantity: str
    unit: str
    parameters: tuple[str, ...]
    text: Mapping[str, str]

    @property
    def is_boolean(self) -> bool:
        return self.op is not None

    def json_value(self, code: int) -> bool | str:
        """The value as it appears in JSON: a bool for boolean relations, the name otherwise."""
        return bool(code) if self.is_boolean else self.values[code]

    def code_of(self, value: Any) -> int:
        """The integer code of a JSON value (bool or value name); raises SpecError otherwise."""
        if self.is_boolean:
            if isinstance(value, bool):
                return int(value)
            if value in ("true", "false"):
                return int(value == "true")
        elif isinstance(value, str) and value in self.values:
            return self.values.index(value)
        raise SpecError(f"relation {self.name!r} has no value {value!r}", field="value")


@dataclass(frozen=True)
class ModeRelation:
    """The relation Q whose value selects the qualitative mode (Definition 1); context only."""

    name: str
    expr: Expression
    cuts: tuple[float, ...]
    values: tuple[str, ...]
    quantity: str
    unit: str


@dataclass(frozen=True)
class Axiom:
    """A domain axiom over literals (relation index, value code): at most / at least one holds."""

    kind: Literal["at_most_one", "at_least_one"]
    literals: tuple[tuple[int, int], ...]


@dataclass(frozen=True)
class ActionSpec:
    """A validated action declaration; ``source`` is the JSON it came from (embedded in models)."""

    name: str
    kind: Literal["free", "constrained"]
    description: str
    context: tuple[ContextField, ...]
    parameters: tuple[Parameter, ...]
    definitions: tuple[tuple[str, Expression], ...]
    features: tuple[Feature, ...]
    relations: tuple[Relation, ...]
    axioms: tuple[Axiom, ...]
    mode: ModeRelation | None
    source: Mapping[str, Any] = field(repr=False, compare=False, hash=False)

    @cached_property
    def modes(self) -> tuple[str, ...]:
        return self.mode.values if self.mode else (DEFAULT_MODE,)

    @cached_property
    def code_dtype(self) -> np.dtype[Any]:
        """The narrowest integer type that holds every relation value code and mode index (int8 for
        the paper's actions): a wider spec in int8 would wrap its codes past 127 to negatives."""
        most = max([len(r.values) for r in self.relations] + [len(self.modes)])
        return np.dtype(np.int8 if most <= 127 else np.int16 if most <= 32767 else np.int32)

    @cached_property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @cached_property
    def relation_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.relations)

    @cached_property
    def feature_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.features)

    @cached_property
    def constraint_dims(self) -> tuple[int, ...]:
        return tuple(i for i, f in enumerate(self.features) if f.is_constraint)

    @cached_property
    def mixed(self) -> bool:
        """Whether some feature is an expression over parameters (F's input is then no longer
        the parameters themselves plus constraints; the verbs go through the chain rule)."""
        return any(f.is_mixed for f in self.features)

    @cached_property
    def free_dims(self) -> tuple[int, ...]:
        """Feature indices that move with the parameters (the parameters' own and mixed ones)."""
        return tuple(i for i, f in enumerate(self.features) if not f.is_constraint)

    @cached_property
    def parameter_dims(self) -> tuple[int, ...]:
        """Feature index of each parameter, in parameter order (a spec without mixed features)."""
        if self.mixed:
            raise SpecError(f"action {self.name!r} has mixed features: F's input is not the parameters themselves", field="features")
        where = {f.parameter: i for i, f in enumerate(self.features) if f.parameter}
        return tuple(where[p] for p in self.parameter_names)

    @cached_property
    def _relation_positions(self) -> dict[str, int]:
        return {r.name: j for j, r in enumerate(self.relations)}

    def relation_index(self, name: str) -> int:
        try:
            return self._relation_positions[name]
        except KeyError:
            raise SpecError(f"action {self.name!r} has no relation {name!r}", field="relation") from None

    def to_dict(self) -> dict[str, Any]:
        return json.loads(json.dumps(self.source))
