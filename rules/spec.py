"""Action specs: an action declared as data (JSON), validated into frozen dataclasses.

A spec holds what the paper's Sec. III-B/D calls the modelled knowledge of an action: its kind
(free or constrained), context fields, parameter vector (names, units, bounds), the feature map
g(E) with its constraint dimensions, the relation vocabulary r(E) (eq. 8-10), the qualitative
mode relation, domain axioms and which parameter drives which relation.
"""
from __future__ import annotations

import json
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache, cached_property
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from .errors import SpecError, UnknownActionError
from .expressions import Expression, compile_expression

__all__ = [
    "ActionSpec",
    "Axiom",
    "ContextField",
    "Feature",
    "Parameter",
    "Relation",
    "ModeRelation",
    "load_action",
    "list_actions",
    "action_origin",
    "spec_from_dict",
    "SPEC_SCHEMA",
]

SPEC_SCHEMA = "execplain.action/1"
_ASP_NAME = re.compile(r"^[a-z][a-zA-Z0-9_]*$")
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
    """A free action parameter with its unit and hard bounds [low, high]."""

    name: str
    unit: str
    low: float
    high: float
    description: str = ""


@dataclass(frozen=True)
class Feature:
    """One dimension of the GP input x = g(E): a parameter, or a constraint computed from the context."""

    name: str
    parameter: str | None
    expr: Expression | None
    unit: str = ""

    @property
    def is_constraint(self) -> bool:
        return self.parameter is None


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
    def parameter_dims(self) -> tuple[int, ...]:
        """Feature index of each parameter, in parameter order."""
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


def spec_from_dict(raw: Mapping[str, Any]) -> ActionSpec:
    """Validate a spec document; every problem raises SpecError naming the entry (see rules.spec_check)."""
    from .spec_check import validate_spec

    return validate_spec(raw)


def _search_dirs() -> list[Path]:
    extra = [Path(p) for p in os.environ.get("EXECPLAIN_ACTIONS_PATH", "").split(os.pathsep) if p]
    return extra + [Path(str(resources.files("rules") / "specs"))]


def list_actions() -> list[str]:
    """Names of the shipped actions and those in ``$EXECPLAIN_ACTIONS_PATH`` directories."""
    return sorted({p.stem for d in _search_dirs() if d.is_dir() for p in d.glob("*.json")})


@cache
def _load_file(path: str) -> ActionSpec:
    try:
        raw = json.loads(Path(path).read_text())
    except json.JSONDecodeError as exc:
        raise SpecError(f"{path}: invalid JSON at line {exc.lineno}: {exc.msg}") from None
    except UnicodeDecodeError:
        raise SpecError(f"{path}: not UTF-8 text") from None
    try:
        return spec_from_dict(raw)
    except SpecError as exc:  # name the file as well as the entry
        raise SpecError(exc.message, field=f"{path}: {exc.field}" if exc.field else path) from None


def action_origin(name: str) -> Literal["user", "shipped"] | None:
    """Where ``load_action(name)`` finds the spec: a ``$EXECPLAIN_ACTIONS_PATH`` directory
    ("user", which shadows a shipped spec of the same name), ``rules/specs`` ("shipped"), or None."""
    if not isinstance(name, str) or not _ASP_NAME.match(name):
        return None
    dirs = _search_dirs()
    for d in dirs[:-1]:
        if (d / f"{name}.json").is_file():
            return "user"
    return "shipped" if (dirs[-1] / f"{name}.json").is_file() else None


def load_action(name: str) -> ActionSpec:
    """The spec named ``name``: user directories first, then the ones shipped in ``rules/specs``."""
    if not isinstance(name, str) or not _ASP_NAME.match(name):
        raise UnknownActionError(f"unknown action {name!r}", field="action")
    for d in _search_dirs():
        path = d / f"{name}.json"
        if path.is_file():
            return _load_file(str(path))
    raise UnknownActionError(f"unknown action {name!r}; known: {', '.join(list_actions())}", field="action")
