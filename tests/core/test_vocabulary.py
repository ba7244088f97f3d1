"""One vocabulary: literals, violations and verdicts are immutable and written the same way by
the Python API, the CLI and the checker's cache."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from execplain.rules.vocabulary import Condition, Verdict, Violation, literal_key, value_from_asp, value_to_asp
from execplain.service.cli import main
from tests.conftest import drawer_context

names = st.from_regex(r"[a-z][a-z0-9_]{0,12}", fullmatch=True)
values = st.one_of(st.booleans(), names.filter(lambda n: n not in ("true", "false")))


@given(relation=names, expected=values, actual=values)
def test_violation_json_and_asp_round_trip(relation, expected, actual):
    v = Violation(relation, expected, actual)
    assert Violation.from_asp(relation, value_to_asp(expected), value_to_asp(actual)) == v
    assert json.loads(json.dumps(v.to_json())) == {"relation": relation, "expected": expected, "actual": actual}
    assert v.to_asp(3) == f"violated(3,{relation},{value_to_asp(expected)})"
    assert v.key == literal_key(relation, value_to_asp(expected)) == Condition(relation, expected).key


@given(relation=names, value=values)
def test_condition_values_are_bools_or_names(relation, value):
    c = Condition.from_asp(relation, value_to_asp(value))
    assert c.value == value and type(c.value) is type(value) and value_from_asp(value) == value
    assert c.to_json() == {"relation": relation, "value": value} and c.to_asp() == f"{relation},{value_to_asp(value)}"


def test_literal_keys():
    assert [literal_key("above", v) for v in (True, "true", False, "false")] == ["above", "above", "not above", "not above"]
    assert literal_key("duration", "short") == "duration=short"


def test_verdict_is_immutable_and_mutation_does_not_leak_through_the_cache(drawer_model):
    spec = drawer_model.spec
    state = np.zeros(len(spec.relations), dtype=np.int8)
    checker = drawer_model.checker()
    first = checker.check_one(state, 0)
    before = first.to_json()
    with pytest.raises(TypeError):
        first.observed["above"] = True  # type: ignore[index]
    with pytest.raises(AttributeError):
        first.violated = ()  # type: ignore[misc]
    with pytest.raises((TypeError, AttributeError)):
        first.violated[0].relation = "x"  # type: ignore[misc]
    again = checker.check_one(state, 0)
    assert again is first and again.to_json() == before  # served from the cache, unchanged


def test_verdict_normalises_asp_constants():
    v = Verdict(False, "default", {"above": "true", "duration": "short"}, (("above", "false", "true"),), (("duration", "short"),))
    assert dict(v.observed) == {"above": True, "duration": "short"}
    assert v.violated == (Violation("above", False, True),) and v.satisfied == (Condition("duration", "short"),)
    assert v.reasons == ("not above",) and v.atoms == ("violated(0,above,false)",)


def test_cli_trace_writes_the_same_violation_json_as_check(drawer_model, tmp_path, capsys):
    path = tmp_path / "m.json"
    path.write_text(json.dumps(drawer_model.to_json()))
    trace = tmp_path / "trace.jsonl"
    assert main(["sample", str(path), "--context", json.dumps(drawer_context()), "--count", "20", "--trace", str(trace)]) == 0
    capsys.readouterr()
    rows = [json.loads(line) for line in trace.read_text().splitlines()[:-1]]
    traced = next(r for r in rows if r["violated"])
    assert all(isinstance(v["expected"], bool) and isinstance(v["actual"], bool) for r in rows for v in r["violated"])
    assert main(["check", str(path), "--context", json.dumps(drawer_context()), "--parameters", json.dumps(traced["parameters"])]) == 0
    assert json.loads(capsys.readouterr().out)["violated"] == traced["violated"]
    assert drawer_model.check(drawer_context(), traced["parameters"]).to_json()["violated"] == traced["violated"]
