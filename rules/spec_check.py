"""Strict validation of an action spec document into an :class:`execplain.rules.spec.ActionSpec`.

Every problem raises :class:`SpecError` naming the entry's path (``relations[3].parameters[1]``):
unknown keys (with the nearest valid one), wrong types, unknown or duplicate names, indices
outside a context vector, expressions whose shapes do not fit. Definitions are resolved by name
(topological order, cycles rejected), so their order in the document does not matter.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np

from .errors import SpecError
from .expressions import Expression, compile_expression
from .spec_keys import RELATION_OPERATORS, check_entry, entry_type_error, is_finite_number, suggest
from .spec_types import ASP_KEYWORDS, ASP_NAME, SPEC_SCHEMA, ActionSpec, Axiom, ContextField, Feature, ModeRelation, Parameter, Relation

__all__ = ["validate_spec", "definition_order", "SPEC_LIMITS"]

MAX_CONTEXT_SIZE = 1024  # numbers in one context vector
# the size of a spec (the same everywhere: a model document embeds its spec, so a spec one
# server accepts must load in every CLI and server); each bounds the work grounding, learning
# and listing a spec causes. The shipped specs use under a tenth of each.
SPEC_LIMITS: dict[str, int] = {
    "bytes": 1024 * 1024,  # the spec document as JSON
    "context": 64,  # context fields
    "parameters": 32,
    "definitions": 256,
    "features": 64,
    "relations": 128,
    "axioms": 256,
    "relation_values": 16,  # values of one ordinal relation (cuts + 1)
    "mode_values": 16,  # values of the mode relation
    # syntax-tree nodes of all the spec's expressions together (definitions, features,
    # relations): each is evaluated for every grounded candidate, so this bounds what one
    # explanation, sample or learn costs per row; the shipped specs use about 200
    "expression_nodes": 4096,
}


def _asp_name(value: Any, where: str) -> str:
    if not isinstance(value, str) or not ASP_NAME.match(value):
        shown = repr(value[:40]) + ("..." if len(value) > 40 else "") if isinstance(value, str) else repr(value)[:40]
        raise SpecError(f"{shown} is not a valid name (a lower-case letter, then letters, digits, _; at most 64 characters)", field=where)
    if value in ASP_KEYWORDS:  # the name is written into the model's ASP program as a constant
        raise SpecError(f"{value!r} is an ASP keyword and cannot be a name (it is written into the model's ASP program)", field=where)
    return value


def _cuts(raw: Mapping[str, Any], where: str) -> tuple[tuple[float, ...], tuple[str, ...]]:
    cuts_raw, values = raw.get("cuts"), raw.get("values")
    if not isinstance(cuts_raw, list) or not cuts_raw:
        raise SpecError("cuts must be a non-empty list of numbers", field=f"{where}.cuts")
    limit = SPEC_LIMITS["mode_values" if where == "mode" else "relation_values"]
    if len(cuts_raw) + 1 > limit:
        raise SpecError(
            f"{len(cuts_raw) + 1} values; a {'mode' if where == 'mode' else 'relation'} has at most {limit} (spec limit)",
            field=f"{where}.values" if isinstance(values, list) and len(values) > limit else f"{where}.cuts",
        )
    for i, c in enumerate(cuts_raw):
        if not is_finite_number(c):
            got = "an integer beyond a float's range" if isinstance(c, int) and not isinstance(c, bool) else repr(c)[:60]
            raise SpecError(f"expected a finite number, got {got}", field=f"{where}.cuts[{i}]")
    cuts = tuple(float(c) for c in cuts_raw)
    if any(b <= a for a, b in zip(cuts, cuts[1:])):
        raise SpecError("cuts must increase strictly", field=f"{where}.cuts")
    if not isinstance(values, list) or len(values) != len(cuts) + 1:
        raise SpecError("values must list one name more than there are cuts", field=f"{where}.values")
    names = tuple(_asp_name(v, f"{where}.values[{i}]") for i, v in enumerate(values))
    if len(set(names)) != len(names) or {"true", "false"} & set(names):
        raise SpecError("values must be distinct and not true/false", field=f"{where}.values")
    return cuts, names


def _duplicate(names: list[str]) -> str | None:
    seen: set[str] = set()
    for n in names:
        if n in seen:
            return n
        seen.add(n)
    return None


def definition_order(exprs: Mapping[str, Expression]) -> list[str]:
    """Definition names so that each comes after the definitions it reads (document order where
    free); a cycle raises SpecError naming it (``definitions: cycle a -> b -> a``)."""
    order: list[str] = []
    state: dict[str, int] = {}  # 1: on the current path, 2: placed

    def visit(name: str, path: list[str]) -> None:
        if state.get(name) == 2:
            return
        if state.get(name) == 1:
            cycle = path[path.index(name) :] + [name]
            raise SpecError(f"cycle {' -> '.join(cycle)}", field="definitions")
        state[name] = 1
        for dep in sorted(exprs[name].names):  # sorted: the same cycle is reported whatever the hash seed
            if dep in exprs:
                visit(dep, path + [name])
        state[name] = 2
        order.append(name)

    for name in exprs:
        visit(name, [])
    return order


def _check_budget(nodes: int, where: str) -> None:
    """SpecError naming ``where`` once the expressions so far hold more nodes than the spec limit."""
    if nodes > SPEC_LIMITS["expression_nodes"]:
        raise SpecError(
            f"the spec's expressions hold {nodes} syntax-tree nodes in all by this one; at most "
            f"{SPEC_LIMITS['expression_nodes']} (spec limit: each is evaluated for every candidate)",
            field=where,
        )


class _Scope:
    """Names known to expressions with their sizes, and which parameters each depends on."""

    def __init__(self, context: list[ContextField], parameters: list[Parameter]) -> None:
        self.sizes: dict[str, int] = {c.name: c.size for c in context} | {p.name: 1 for p in parameters}
        self.params = frozenset(p.name for p in parameters)
        self.depends: dict[str, frozenset[str]] = {n: frozenset([n]) for n in self.sizes}
        self.probe: dict[str, np.ndarray] = {}
        self.nodes = 0  # syntax-tree nodes compiled so far (SPEC_LIMITS["expression_nodes"])
        # a row count unlike any vector size, so numpy cannot broadcast a vector against a column
        sizes = {c.size for c in context}
        self.rows = next(n for n in range(2, len(sizes) + 3) if n not in sizes)
        for c in context:  # positive values: no sqrt warnings while probing shapes
            self.probe[c.name] = np.full((self.rows,) if c.size == 1 else (self.rows, c.size), 0.5)
        for p in parameters:
            self.probe[p.name] = np.full(self.rows, 0.25)

    def compile(self, src: Any, where: str, scalar: bool = True) -> Expression:
        """Compile ``src``, check its names and indices, and its shape by evaluating it once."""
        if not isinstance(src, str):
            raise entry_type_error(where, "an expression string", src)
        expr = compile_expression(src, where)
        self.nodes += expr.size
        _check_budget(self.nodes, where)
        for name in sorted(expr.names):
            if name not in self.sizes:
                raise SpecError(f"unknown name {name!r} in {src!r}{suggest(name, self.sizes)}", field=where)
        for name, i in sorted(expr.subscripts):
            size = self.sizes[name]
            if size == 1:
                raise SpecError(f"{name!r} is a single number and takes no index: write {name}, not {name}[{i}]", field=where)
            if i >= size:
                raise SpecError(f"index {i} out of range in {name}[{i}]: {name!r} has {size} numbers (indices 0..{size - 1})", field=where)
        size = self._size_of(expr, where)
        if scalar and size != 1:
            raise SpecError(f"{src!r} is a vector of {size} numbers; index it to get one number", field=where)
        return expr

    def _size_of(self, expr: Expression, where: str) -> int:
        try:
            with np.errstate(all="ignore"):
                value = np.asarray(expr(self.probe))
        except RecursionError:
            raise SpecError(f"cannot evaluate {expr.source[:60]!r}: nested too deeply", field=where) from None
        except (ValueError, TypeError):  # numpy broadcasting: vectors of different sizes, or a vector with a number per row
            raise SpecError(
                f"cannot evaluate {expr.source!r}: it combines vectors of different sizes, or a vector with a number "
                "per experience (index the vector: name[i])",
                field=where,
            ) from None
        if value.ndim == 0 or value.shape == (self.rows,):
            return 1
        if value.ndim == 2 and value.shape[0] == self.rows:
            return int(value.shape[1])
        raise SpecError(f"cannot evaluate {expr.source!r} to one number or vector per experience", field=where)

    def define(self, name: str, expr: Expression, where: str) -> None:
        self.sizes[name] = self._size_of(expr, where)
        with np.errstate(all="ignore"):
            self.probe[name] = np.asarray(expr(self.probe), dtype=float)
        self.depends[name] = self.roots(expr)

    def roots(self, expr: Expression) -> frozenset[str]:
        return frozenset().union(*(self.depends[n] for n in expr.names)) if expr.names else frozenset()


def _context(raw: Any) -> list[ContextField]:
    if not isinstance(raw, list):
        raise entry_type_error("context", "a list of context entries", raw)
    out = []
    for i, c in enumerate(raw):
        w = f"context[{i}]"
        c = check_entry(c, "context", w)
        size = c.get("size", 1)
        if not 1 <= size <= MAX_CONTEXT_SIZE:
            raise SpecError(f"size must be an integer from 1 to {MAX_CONTEXT_SIZE}", field=f"{w}.size")
        out.append(ContextField(_asp_name(c["name"], f"{w}.name"), size, c.get("unit", ""), c.get("description", "")))
    return out


def _relative_to(raw: Any, context: list[ContextField], where: str) -> tuple[str, str, int] | None:
    """A parameter's optional ``relative_to``: {"min": field, "max": field, "axis": i}."""
    if raw is None:
        return None
    if set(raw) != {"min", "max", "axis"}:
        raise SpecError('relative_to must be {"min": field, "max": field, "axis": index}', field=where)
    sizes = {c.name: c.size for c in context}
    for key in ("min", "max"):
        if raw[key] not in sizes:
            raise SpecError(f"{raw[key]!r} is not a context field{suggest(str(raw[key]), sizes)}", field=f"{where}.{key}")
    axis = raw["axis"]
    if sizes[raw["min"]] != sizes[raw["max"]] or isinstance(axis, bool) or not isinstance(axis, int) or not 0 <= axis < sizes[raw["min"]]:
        raise SpecError("min and max must have the same size and axis must index them", field=f"{where}.axis")
    return (str(raw["min"]), str(raw["max"]), int(axis))


def _parameters(raw: Any, context: list[ContextField]) -> list[Parameter]:
    if not isinstance(raw, list) or not raw:
        raise SpecError("an action needs at least one parameter", field="parameters")
    out = []
    for i, p in enumerate(raw):
        w = f"parameters[{i}]"
        p = check_entry(p, "parameters", w)
        low, high = float(p["low"]), float(p["high"])
        if not low < high:
            raise SpecError(f"low ({low:g}) must be below high ({high:g})", field=w)
        out.append(
            Parameter(
                _asp_name(p["name"], f"{w}.name"),
                p.get("unit", ""),
                low,
                high,
                p.get("description", ""),
                _relative_to(p.get("relative_to"), context, f"{w}.relative_to"),
            )
        )
    return out


def _definitions(raw: Any, scope: _Scope) -> list[tuple[str, Expression]]:
    if not isinstance(raw, Mapping):
        raise entry_type_error("definitions", "an object (name -> expression)", raw)
    exprs: dict[str, Expression] = {}
    for dname, src in raw.items():
        w = f"definitions.{dname}"
        _asp_name(dname, w)
        if dname in scope.sizes:
            raise SpecError("a definition may not shadow a context field or parameter", field=w)
        if not isinstance(src, str):
            raise entry_type_error(w, "an expression string", src)
        exprs[dname] = compile_expression(src, w)
        _check_budget(sum(e.size for e in exprs.values()), w)  # before any shape is probed: an over-budget spec is refused cheaply
    for dname, expr in exprs.items():  # names first, so a typo is reported before any cycle
        for name in sorted(expr.names):
            if name not in scope.sizes and name not in exprs:
                raise SpecError(
                    f"unknown name {name!r} in {expr.source!r}{suggest(name, set(scope.sizes) | set(exprs))}", field=f"definitions.{dname}"
                )
    out = []
    for dname in definition_order(exprs):
        w = f"definitions.{dname}"
        expr = scope.compile(exprs[dname].source, w, scalar=False)
        scope.define(dname, expr, w)
        out.append((dname, expr))
    return out


def _features(raw: Any, parameters: list[Parameter], scope: _Scope) -> list[Feature]:
    if not isinstance(raw, list):
        raise entry_type_error("features", "a list of feature entries", raw)
    units = {p.name: p.unit for p in parameters}
    out: list[Feature] = []
    seen: dict[str, int] = {}
    for i, f in enumerate(raw):
        w = f"features[{i}]"
        f = check_entry(f, "features", w)
        fname = _asp_name(f["name"], f"{w}.name")
        if ("parameter" in f) == ("expr" in f):
            raise SpecError("a feature has either 'parameter' or 'expr'", field=w)
        if "parameter" in f:
            pname = f["parameter"]
            if pname not in units:
                raise SpecError(f"unknown parameter {pname!r}{suggest(pname, units)}", field=f"{w}.parameter")
            if pname in seen:
                raise SpecError(f"parameter {pname!r} is already features[{seen[pname]}]", field=f"{w}.parameter")
            seen[pname] = i
            out.append(Feature(fname, pname, None, f.get("unit", units[pname]), (pname,)))
        else:
            expr = scope.compile(f["expr"], f"{w}.expr")
            roots = scope.roots(expr)
            if not roots:
                raise SpecError(f"{expr.source!r} is a constant: a feature reads the context or a parameter", field=f"{w}.expr")
            drivers = tuple(p.name for p in parameters if p.name in roots)
            out.append(Feature(fname, None, expr, f.get("unit", ""), drivers))
    driven = {p for f in out for p in f.parameters}
    for i, p in enumerate(parameters):
        if p.name not in driven:
            raise SpecError(
                f'parameter {p.name!r} drives no feature: add {{"parameter": "{p.name}"}} to features or use it in a feature\'s expr '
                "(F could not tell its values apart)",
                field=f"parameters[{i}]",
            )
    dup = _duplicate([f.name for f in out])
    if dup:
        raise SpecError(f"{dup!r} defined twice", field="features")
    return out


def _relation(r: Any, i: int, scope: _Scope) -> Relation:
    w = f"relations[{i}]"
    r = check_entry(r, "relations", w)
    rname = _asp_name(r["name"], f"{w}.name")
    expr = scope.compile(r["expr"], f"{w}.expr")
    cuts: tuple[float, ...]
    values: tuple[str, ...]
    if "op" in r or "threshold" in r:
        if "cuts" in r or "values" in r:
            raise SpecError("a relation has op and threshold (boolean), or cuts and values (ordinal), not both", field=w)
        for k in ("op", "threshold"):
            if k not in r:
                raise SpecError(f"missing key {k!r} (a boolean relation has op and threshold)", field=f"{w}.{k}")
        op = r["op"]
        if op not in RELATION_OPERATORS:
            raise SpecError(f"op must be one of {', '.join(RELATION_OPERATORS)}, got {op!r}", field=f"{w}.op")
        threshold = float(r["threshold"])
        if op.startswith("abs") and threshold < 0:
            raise SpecError(f"{op} needs a threshold >= 0", field=f"{w}.threshold")
        cuts, values = (), ("false", "true")
    elif "cuts" in r or "values" in r:
        op, threshold = None, None
        cuts, values = _cuts(r, w)
    else:
        raise SpecError("missing key 'op' (with threshold: a boolean relation) or 'cuts' (with values: an ordinal one)", field=w)
    drivers = r.get("parameters")
    if drivers is None:
        drivers = sorted(scope.roots(expr) & scope.params)
    for j, d in enumerate(drivers):
        if not isinstance(d, str) or d not in scope.params:
            raise SpecError(f"unknown parameter {d!r}{suggest(d, scope.params)}", field=f"{w}.parameters[{j}]")
    if _duplicate(drivers):
        raise SpecError(f"{_duplicate(drivers)!r} listed twice", field=f"{w}.parameters")
    text = r.get("text", {})
    keys = ("false", "true") if op is not None else values
    for k, sentence in text.items():
        if k not in keys:
            raise SpecError(f"unknown value {k!r}{suggest(k, keys)}", field=f"{w}.text")
        if not isinstance(sentence, str):
            raise entry_type_error(f"{w}.text.{k}", "a sentence (string)", sentence)
    return Relation(rname, expr, values, op, threshold, cuts, r.get("quantity", expr.source), r.get("unit", ""), tuple(drivers), dict(text))


def _relations(raw: Any, scope: _Scope) -> list[Relation]:
    if not isinstance(raw, list) or not raw:
        raise SpecError("an action needs a non-empty list of relations", field="relations")
    out = [_relation(r, i, scope) for i, r in enumerate(raw)]
    dup = _duplicate([r.name for r in out])
    if dup:
        raise SpecError(f"{dup!r} defined twice", field="relations")
    return out


def _axioms(raw: Any, relations: list[Relation]) -> list[Axiom]:
    if not isinstance(raw, list):
        raise entry_type_error("axioms", "a list of axiom entries", raw)
    names = [r.name for r in relations]
    out = []
    for i, a in enumerate(raw):
        w = f"axioms[{i}]"
        a = check_entry(a, "axioms", w)
        if len(a) != 1:  # (after nulls are dropped)
            raise SpecError('an axiom is {"at_most_one": [...]} or {"at_least_one": [...]}', field=w)
        akind, lits = next(iter(a.items()))
        parsed = []
        for j, lit in enumerate(lits):
            lw = f"{w}.{akind}[{j}]"
            if not isinstance(lit, list) or len(lit) != 2:
                raise SpecError(f"a literal is [relation, value], got {json.dumps(lit)[:40]}", field=lw)
            if lit[0] not in names:
                raise SpecError(f"unknown relation {lit[0]!r}{suggest(lit[0], names)}", field=lw)
            rel = relations[names.index(lit[0])]
            try:
                parsed.append((names.index(lit[0]), rel.code_of(lit[1])))
            except SpecError as exc:
                raise SpecError(exc.message, field=lw) from None
        out.append(Axiom("at_most_one" if akind == "at_most_one" else "at_least_one", tuple(parsed)))
    return out


def _mode(raw: Any, scope: _Scope) -> ModeRelation | None:
    if raw is None:
        return None
    raw = check_entry(raw, "mode", "mode")
    mname = _asp_name(raw["name"], "mode.name")
    expr = scope.compile(raw["expr"], "mode.expr")
    if scope.roots(expr) & scope.params:
        raise SpecError("the mode relation may depend on the context only", field="mode.expr")
    cuts, values = _cuts(raw, "mode")
    return ModeRelation(mname, expr, cuts, values, raw.get("quantity", expr.source), raw.get("unit", ""))


def _check_size(raw: Mapping[str, Any]) -> None:
    """SpecError naming the first section over its :data:`SPEC_LIMITS` entry, before any of it is compiled."""
    for section in ("context", "parameters", "definitions", "features", "relations", "axioms"):
        entries = raw.get(section)
        if isinstance(entries, (list, Mapping)) and len(entries) > SPEC_LIMITS[section]:
            raise SpecError(f"{len(entries)} entries; a spec has at most {SPEC_LIMITS[section]} {section} (spec limit)", field=section)
    try:
        size = len(json.dumps(raw, ensure_ascii=False).encode("utf-8", "surrogatepass"))
    except (TypeError, ValueError, RecursionError):
        return  # not JSON data: the entry checks name the bad value
    if size > SPEC_LIMITS["bytes"]:
        raise SpecError(f"the spec takes {size} bytes as JSON; at most {SPEC_LIMITS['bytes']} (spec limit)")


def validate_spec(raw: Any) -> ActionSpec:
    """Validate a spec document; every problem raises SpecError naming the entry."""
    if not isinstance(raw, Mapping):
        raise SpecError("an action spec must be a JSON object")
    _check_size(raw)
    source = raw
    raw = check_entry(raw, "action", "")
    if raw.get("schema", SPEC_SCHEMA) != SPEC_SCHEMA:
        raise SpecError(f"unsupported schema {raw.get('schema')!r}, expected {SPEC_SCHEMA!r}", field="schema")
    name = _asp_name(raw["name"], "name")
    kind = raw["kind"]
    if kind not in ("free", "constrained"):
        raise SpecError(f"kind must be 'free' or 'constrained', got {kind!r}", field="kind")
    context = _context(raw["context"])
    parameters = _parameters(raw["parameters"], context)
    for section, entries in (("context", context), ("parameters", parameters)):
        dup = _duplicate([e.name for e in entries])
        if dup:
            raise SpecError(f"{dup!r} defined twice", field=section)
    both = sorted({c.name for c in context} & {p.name for p in parameters})
    if both:
        raise SpecError(f"{both[0]!r} is both a context field and a parameter", field="parameters")
    scope = _Scope(context, parameters)
    definitions = _definitions(raw.get("definitions", {}), scope)
    features = _features(raw["features"], parameters, scope)
    if (kind == "free") != (not any(f.is_constraint for f in features)):
        raise SpecError("a free action has no constraint features; a constrained one has at least one", field="features")
    relations = _relations(raw["relations"], scope)
    axioms = _axioms(raw.get("axioms", []), relations)
    mode = _mode(raw.get("mode"), scope)
    return ActionSpec(
        name,
        kind,
        raw.get("description", ""),
        tuple(context),
        tuple(parameters),
        tuple(definitions),
        tuple(features),
        tuple(relations),
        tuple(axioms),
        mode,
        json.loads(json.dumps(source)),
    )
