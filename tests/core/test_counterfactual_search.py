"""Counterfactual fixes are right for any expression (min, max, abs, products): checked against a
brute-force oracle on generated piecewise expressions, and never a fix that clingo rejects."""

from __future__ import annotations

import operator
from functools import cache

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from execplain.reasoning.counterfactual import counterfactual
from execplain.reasoning.feasible import default_margin, holding_intervals
from execplain.reasoning.model import ExecutionModel, learn_model
from execplain.rules.learn import Literal, ModePreconditions
from execplain.rules.spec import spec_from_dict

OPS = {
    "<": operator.lt,
    "<=": operator.le,
    ">": operator.gt,
    ">=": operator.ge,
    "abs<=": lambda q, t: np.abs(q) <= t,
    "abs<": lambda q, t: np.abs(q) < t,
}
ORACLE_GRID = np.linspace(-1.0, 1.0, 400_001)  # 5e-6 spacing
WIDE = 0.005  # the oracle's regions eroded by this much: what a 2049-point search must never miss


def _spec(exprs: list[tuple[str, str, float]], names: tuple[str, ...] = ("p",)) -> dict:
    return {
        "name": "probe",
        "kind": "free",
        "context": [{"name": "c", "size": 1}],
        "parameters": [{"name": n, "low": -1.0, "high": 1.0} for n in names],
        "features": [{"name": n, "parameter": n} for n in names],
        "relations": [{"name": f"r{i}", "expr": src, "op": op, "threshold": t} for i, (src, op, t) in enumerate(exprs)],
    }


@cache
def _success_model(width: int):
    """One fitted F reused by every generated spec of that many parameters (F is not under test)."""
    names = tuple(f"p{i}" for i in range(width))
    spec = spec_from_dict(_spec([(names[0], ">", 0.0)], names))
    rng = np.random.default_rng(0)
    exps = [
        {"action": "probe", "context": {"c": 0.5}, "parameters": {n: float(v) for n, v in zip(names, row)}, "success": bool(row[0] > 0)}
        for row in rng.uniform(-1, 1, (12, width))
    ]
    return learn_model(spec, exps).success_model


def _model(exprs: list[tuple[str, str, float]], values: list[bool], names: tuple[str, ...] = ("p",)) -> ExecutionModel:
    spec = spec_from_dict(_spec(exprs, names))
    lits = tuple(Literal(f"r{i}", v, 1.0, 0.0, 10) for i, v in enumerate(values))
    pre = {"default": ModePreconditions("default", 10, 10, lits, ())}
    return ExecutionModel(spec, pre, _success_model(len(names)))


# generated expressions as (source text, numpy function of (p, c)) pairs: the oracle never parses the text
def _leaf() -> st.SearchStrategy:
    consts = st.floats(-1.0, 1.0, allow_nan=False).map(lambda v: round(v, 2))
    return st.one_of(
        st.just(("p", lambda p, c: p)),
        st.just(("c", lambda p, c: np.full_like(p, c))),
        consts.map(lambda v: (repr(v), lambda p, c, v=v: np.full_like(p, v))),
    )


def _node(children: st.SearchStrategy) -> st.SearchStrategy:
    def combine(kind: str, a: tuple, b: tuple) -> tuple:
        (sa, fa), (sb, fb) = a, b
        match kind:
            case "min":
                return f"min({sa}, {sb})", lambda p, c: np.minimum(fa(p, c), fb(p, c))
            case "max":
                return f"max({sa}, {sb})", lambda p, c: np.maximum(fa(p, c), fb(p, c))
            case "abs":
                return f"abs({sa})", lambda p, c: np.abs(fa(p, c))
            case "mul":
                return f"({sa}) * ({sb})", lambda p, c: fa(p, c) * fb(p, c)
            case "add":
                return f"({sa}) + ({sb})", lambda p, c: fa(p, c) + fb(p, c)
        return f"({sa}) - ({sb})", lambda p, c: fa(p, c) - fb(p, c)

    return st.builds(combine, st.sampled_from(["min", "max", "abs", "mul", "add", "sub"]), children, children)


EXPRESSIONS = st.recursive(_leaf(), _node, max_leaves=6).filter(lambda e: "p" in e[0])
RELATIONS = st.tuples(EXPRESSIONS, st.sampled_from(sorted(OPS)), st.floats(-0.5, 0.5).map(lambda v: round(v, 3)), st.booleans())


def _holds(relations: list, p: np.ndarray, c: float) -> np.ndarray:
    ok = np.ones(p.shape, dtype=bool)
    for (_, fn), op, t, want in relations:
        t = abs(t) if op.startswith("abs") else t
        ok &= OPS[op](fn(p, c), t) == want
    return ok


def _wide(good: np.ndarray) -> np.ndarray:
    """The oracle's good points with WIDE of good points either side (or up to a bound)."""
    k = int(round(WIDE / (ORACLE_GRID[1] - ORACLE_GRID[0])))
    bad = np.flatnonzero(~good)
    if bad.size == 0:
        return good.copy()
    idx = np.arange(good.size)  # distance in grid steps to the nearest bad point
    pos = np.searchsorted(bad, idx)
    left = np.where(pos > 0, idx - bad[np.maximum(pos - 1, 0)], np.inf)
    right = np.where(pos < bad.size, bad[np.minimum(pos, bad.size - 1)] - idx, np.inf)
    return np.minimum(left, right) > k


def _wide_distance(good: np.ndarray, x0: float) -> float:
    """Distance from x0 to the nearest wide good oracle point (inf when there is none)."""
    wide = _wide(good)
    if not wide.any():
        return np.inf
    return float(np.min(np.abs(ORACLE_GRID[wide] - x0)))


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(relations=st.lists(RELATIONS, min_size=1, max_size=2), x0=st.floats(-1.0, 1.0), c=st.floats(-1.0, 1.0).map(lambda v: round(v, 2)))
def test_fix_is_verified_and_no_farther_than_the_oracles_nearest(relations, x0, c):
    exprs = [(e[0], op, abs(t) if op.startswith("abs") else t) for e, op, t, _ in relations]
    model = _model(exprs, [want for *_, want in relations])
    context = {"c": np.asarray([c])}
    vector = np.asarray([x0])
    if _holds(relations, vector, c)[0]:
        return  # accepted: nothing to fix
    good = _holds(relations, ORACLE_GRID, c)
    nearest = _wide_distance(good, x0)
    cf = counterfactual(model, model.ground(context, vector[None, :]), vector, "default")
    if cf.parameters is None:
        assert nearest == np.inf, (exprs, x0, c, cf.reason)  # the oracle has no region the search could not miss
        return
    p = cf.parameters["p"]
    assert cf.verified and -1.0 <= p <= 1.0
    assert _holds(relations, np.asarray([p]), c)[0], (exprs, x0, p)  # the oracle agrees with clingo
    assert abs(p - x0) <= nearest + 1e-9, (exprs, x0, p, nearest)


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
@settings(max_examples=40, deadline=None)
@given(relations=st.lists(RELATIONS, min_size=1, max_size=2), c=st.floats(-1.0, 1.0).map(lambda v: round(v, 2)))
def test_holding_intervals_cover_the_oracles_wide_regions_and_only_good_points(relations, c):
    exprs = [(e[0], op, abs(t) if op.startswith("abs") else t) for e, op, t, _ in relations]
    model = _model(exprs, [want for *_, want in relations])
    lits = [(j, int(want)) for j, (*_, want) in enumerate(relations)]
    ints = holding_intervals(model.spec, {"c": np.asarray([c])}, np.asarray([0.0]), 0, lits)
    good = _holds(relations, ORACLE_GRID, c)
    inside = np.zeros(ORACLE_GRID.size, dtype=bool)
    for lo, hi in ints:
        inside |= (ORACLE_GRID >= lo) & (ORACLE_GRID <= hi)
        assert _holds(relations, np.asarray([lo, hi, (lo + hi) / 2]), c).all()  # edges on the side where the literals hold
    assert inside[_wide(good)].all()  # a good point with good points WIDE either side is never missed


@settings(max_examples=30, deadline=None)
@given(
    x0=st.floats(-1.0, 1.0),
    y0=st.floats(-1.0, 1.0),
    t=st.floats(-0.5, 0.5),
    kind=st.sampled_from(["min", "max", "mul", "hypot"]),
    want=st.booleans(),
)
def test_relations_driven_by_two_parameters_get_a_verified_fix_or_none(x0, y0, t, kind, want):
    src = {"min": "min(p0, p1)", "max": "max(p0 - 0.5, -p1)", "mul": "p0 * p1", "hypot": "hypot(p0, p1 - 0.3)"}[kind]
    model = _model([(src, ">", round(t, 3))], [want], ("p0", "p1"))
    vector = np.asarray([x0, y0])
    cf = counterfactual(model, model.ground({"c": np.asarray([0.0])}, vector[None, :]), vector, "default")
    if cf.parameters is not None:
        row = np.asarray([[cf.parameters["p0"], cf.parameters["p1"]]])
        assert cf.verified and model.checker().check_one(model.ground({"c": np.asarray([0.0])}, row).states[0], 0).accepted


@pytest.mark.parametrize("dy,fix", [(-0.09, True), (-0.075, True), (0.09, True)])
def test_min_margin_relation_of_the_issue_gets_the_nearest_fix(dy, fix):
    """inside_y on min(py - lo, hi - py) >= 0.02: dy = -0.09 and -0.075 move up, towards 0."""
    doc = _spec([("min(p - (-0.08), 0.08 - p)", ">=", 0.02)])
    doc["parameters"][0].update(low=-0.15, high=0.15, unit="m")
    spec = spec_from_dict(doc)
    pre = {"default": ModePreconditions("default", 10, 10, (Literal("r0", True, 1.0, 0.0, 10),), ())}
    model = ExecutionModel(spec, pre, _success_model(1))
    vector = np.asarray([dy])
    cf = counterfactual(model, model.ground({"c": np.asarray([0.0])}, vector[None, :]), vector, "default")
    assert cf.verified is fix
    expected = -0.06 + default_margin("m") if dy < 0 else 0.06 - default_margin("m")
    assert cf.parameters["p"] == pytest.approx(expected, abs=1e-6)
