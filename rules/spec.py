"""Action specs: an action declared as data (JSON), validated into frozen dataclasses.

A spec holds what the paper's Sec. III-B/D calls the modelled knowledge of an action: its kind
(free or constrained), context fields, parameter vector (names, units, bounds), the feature map
g(E) with its constraint dimensions, the relation vocabulary r(E) (eq. 8-10), the qualitative
mode relation, domain axioms and which parameter drives which relation.
"""
from __future__ import annotations

import json
import math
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
    "spec_from_dict",
    "SPEC_SCHEMA",
]

SPEC_SCHEMA = "execplain.action/1"
_ASP_NAME = re.compile(r"^[a-z][a-zA-Z0-9_]*$")
_OPS = ("<", "<=", ">", ">=", "abs<=", "abs<")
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


def _require(d: Mapping[str, Any], key: str, where: str) -> Any:
    if key not in d:
        raise SpecError(f"missing key {key!r}", field=where)
    return d[key]


def _asp_name(value: Any, where: str) -> str:
    if not isinstance(value, str) or not _ASP_NAME.match(value):
        raise SpecError(f"{value!r} is not a valid name (lower-case letter, then letters, digits, _)", field=where)
    return value


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SpecError(f"expected a finite number, got {value!r}", field=where)
    return float(value)


def _cuts(raw: Any, values: Any, where: str) -> tuple[tuple[float, ...], tuple[str, ...]]:
    if not isinstance(raw, list) or not raw:
        raise SpecError("cuts must be a non-empty list of numbers", field=f"{where}.cuts")
    cuts = tuple(_number(c, f"{where}.cuts[{i}]") for i, c in enumerate(raw))
    if any(b <= a for a, b in zip(cuts, cuts[1:])):
        raise SpecError("cuts must increase strictly", field=f"{where}.cuts")
    if not isinstance(values, list) or len(values) != len(cuts) + 1:
        raise SpecError("values must list one name more than there are cuts", field=f"{where}.values")
    names = tuple(_asp_name(v, f"{where}.values[{i}]") for i, v in enumerate(values))
    if len(set(names)) != len(names) or {"true", "false"} & set(names):
        raise SpecError("values must be distinct and not true/false", field=f"{where}.values")
    return cuts, names


def _relative_to(raw: Any, context: list[ContextField], where: str) -> tuple[str, str, int] | None:
    """Validate a parameter's optional ``relative_to``: {"min": field, "max": field, "axis": i}."""
    if raw is None:
        return None
    if not isinstance(raw, Mapping) or set(raw) != {"min", "max", "axis"}:
        raise SpecError('relative_to must be {"min": field, "max": field, "axis": index}', field=where)
    sizes = {c.name: c.size for c in context}
    for key in ("min", "max"):
        if raw[key] not in sizes:
            raise SpecError(f"{raw[key]!r} is not a context field", field=f"{where}.{key}")
    axis = raw["axis"]
    if sizes[raw["min"]] != sizes[raw["max"]] or isinstance(axis, bool) or not isinstance(axis, int) or not 0 <= axis < sizes[raw["min"]]:
        raise SpecError("min and max must have the same size and axis must index them", field=f"{where}.axis")
    return (str(raw["min"]), str(raw["max"]), int(axis))


def spec_from_dict(raw: Mapping[str, Any]) -> ActionSpec:
    """Validate a spec document; every problem raises SpecError naming the field."""
    if not isinstance(raw, Mapping):
        raise SpecError("an action spec must be a JSON object")
    if raw.get("schema", SPEC_SCHEMA) != SPEC_SCHEMA:
        raise SpecError(f"unsupported schema {raw.get('schema')!r}, expected {SPEC_SCHEMA!r}", field="schema")
    name = _asp_name(_require(raw, "name", "name"), "name")
    kind = _require(raw, "kind", "kind")
    if kind not in ("free", "constrained"):
        raise SpecError(f"kind must be 'free' or 'constrained', got {kind!r}", field="kind")

    context: list[ContextField] = []
    for i, c in enumerate(_require(raw, "context", "context")):
        w = f"context[{i}]"
        size = c.get("size", 1) if isinstance(c, Mapping) else None
        if not isinstance(size, int) or isinstance(size, bool) or size < 1:
            raise SpecError("size must be a positive integer", field=f"{w}.size")
        context.append(ContextField(_asp_name(_require(c, "name", w), f"{w}.name"), size, str(c.get("unit", "")), str(c.get("description", ""))))

    parameters: list[Parameter] = []
    for i, p in enumerate(_require(raw, "parameters", "parameters")):
        w = f"parameters[{i}]"
        low, high = _number(_require(p, "low", w), f"{w}.low"), _number(_require(p, "high", w), f"{w}.high")
        if not low < high:
            raise SpecError("low must be below high", field=w)
        parameters.append(Parameter(_asp_name(_require(p, "name", w), f"{w}.name"), str(p.get("unit", "")), low, high, str(p.get("description", "")),
                                    _relative_to(p.get("relative_to"), context, f"{w}.relative_to")))
    if not parameters:
        raise SpecError("an action needs at least one parameter", field="parameters")

    context_names = {c.name for c in context}
    param_names = {p.name for p in parameters}
    if len(context_names) != len(context) or len(param_names) != len(parameters) or context_names & param_names:
        raise SpecError("context and parameter names must be distinct", field="parameters")

    known = set(context_names | param_names)
    depends: dict[str, frozenset[str]] = {n: frozenset([n]) for n in known}

    def compiled(src: Any, where: str) -> Expression:
        if not isinstance(src, str):
            raise SpecError("expected an expression string", field=where)
        expr = compile_expression(src, where)
        unknown = sorted(expr.names - known)
        if unknown:
            raise SpecError(f"unknown name(s) {unknown} in {src!r}", field=where)
        return expr

    def roots(expr: Expression) -> frozenset[str]:
        return frozenset().union(*(depends[n] for n in expr.names)) if expr.names else frozenset()

    definitions: list[tuple[str, Expression]] = []
    for dname, src in dict(raw.get("definitions") or {}).items():
        w = f"definitions.{dname}"
        _asp_name(dname, w)
        if dname in known:
            raise SpecError("a definition may not shadow a context field or parameter", field=w)
        expr = compiled(src, w)
        definitions.append((dname, expr))
        depends[dname] = roots(expr)
        known.add(dname)

    features: list[Feature] = []
    seen_params: list[str] = []
    for i, f in enumerate(_require(raw, "features", "features")):
        w = f"features[{i}]"
        fname = _asp_name(_require(f, "name", w), f"{w}.name")
        if "parameter" in f:
            pname = f["parameter"]
            if pname not in param_names:
                raise SpecError(f"unknown parameter {pname!r}", field=f"{w}.parameter")
            seen_params.append(pname)
            features.append(Feature(fname, pname, None, next(p.unit for p in parameters if p.name == pname)))
        else:
            expr = compiled(_require(f, "expr", w), f"{w}.expr")
            if roots(expr) & param_names:
                raise SpecError("a constraint feature may depend on the context only", field=f"{w}.expr")
            features.append(Feature(fname, None, expr, str(f.get("unit", ""))))
    if sorted(seen_params) != sorted(param_names):
        raise SpecError("every parameter must appear exactly once as a feature", field="features")
    n_constraints = sum(f.is_constraint for f in features)
    if (kind == "free") != (n_constraints == 0):
        raise SpecError("a free action has no constraint features; a constrained one has at least one", field="features")

    relations: list[Relation] = []
    for i, r in enumerate(_require(raw, "relations", "relations")):
        w = f"relations[{i}]"
        rname = _asp_name(_require(r, "name", w), f"{w}.name")
        expr = compiled(_require(r, "expr", w), f"{w}.expr")
        cuts: tuple[float, ...]
        values: tuple[str, ...]
        if "op" in r:
            if r["op"] not in _OPS:
                raise SpecError(f"op must be one of {_OPS}", field=f"{w}.op")
            op, threshold, cuts, values = str(r["op"]), _number(_require(r, "threshold", w), f"{w}.threshold"), (), ("false", "true")
        else:
            op, threshold = None, None
            cuts, values = _cuts(r.get("cuts"), r.get("values"), w)
        drivers = r.get("parameters")
        if drivers is None:
            drivers = sorted(roots(expr) & param_names)
        if not isinstance(drivers, list) or any(d not in param_names for d in drivers):
            raise SpecError("parameters must list parameter names", field=f"{w}.parameters")
        text = r.get("text") or {}
        if not isinstance(text, Mapping):
            raise SpecError("text must map values to sentences", field=f"{w}.text")
        relations.append(Relation(rname, expr, values, op, threshold, cuts, str(r.get("quantity", expr.source)), str(r.get("unit", "")), tuple(drivers), dict(text)))
    names = [r.name for r in relations]
    if not relations or len(set(names)) != len(names):
        raise SpecError("relations must be a non-empty list of distinctly named relations", field="relations")

    axioms: list[Axiom] = []
    for i, a in enumerate(raw.get("axioms") or []):
        w = f"axioms[{i}]"
        if not isinstance(a, Mapping) or len(a) != 1 or next(iter(a)) not in ("at_most_one", "at_least_one"):
            raise SpecError("an axiom is {'at_most_one': [...]} or {'at_least_one': [...]}", field=w)
        akind, lits = next(iter(a.items()))
        parsed = []
        for j, lit in enumerate(lits):
            if not isinstance(lit, list) or len(lit) != 2 or lit[0] not in names:
                raise SpecError("a literal is [relation, value]", field=f"{w}.{akind}[{j}]")
            rel = relations[names.index(lit[0])]
            parsed.append((names.index(lit[0]), rel.code_of(lit[1])))
        axioms.append(Axiom(akind, tuple(parsed)))

    mode = None
    if raw.get("mode") is not None:
        m = raw["mode"]
        mname = _asp_name(_require(m, "name", "mode"), "mode.name")
        expr = compiled(_require(m, "expr", "mode"), "mode.expr")
        if roots(expr) & param_names:
            raise SpecError("the mode relation may depend on the context only", field="mode.expr")
        mode_cuts, mode_values = _cuts(m.get("cuts"), m.get("values"), "mode")
        mode = ModeRelation(mname, expr, mode_cuts, mode_values, str(m.get("quantity", expr.source)), str(m.get("unit", "")))

    return ActionSpec(name, kind, str(raw.get("description", "")), tuple(context), tuple(parameters), tuple(definitions),
                      tuple(features), tuple(relations), tuple(axioms), mode, json.loads(json.dumps(raw)))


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
    return spec_from_dict(raw)


def load_action(name: str) -> ActionSpec:
    """The spec named ``name``: user directories first, then the ones shipped in ``rules/specs``."""
    if not isinstance(name, str) or not _ASP_NAME.match(name):
        raise UnknownActionError(f"unknown action {name!r}", field="action")
    for d in _search_dirs():
        path = d / f"{name}.json"
        if path.is_file():
            return _load_file(str(path))
    raise UnknownActionError(f"unknown action {name!r}; known: {', '.join(list_actions())}", field="action")
