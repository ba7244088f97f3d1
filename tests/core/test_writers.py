"""ASP and PDDL writers: golden files for the shipped models, deterministic output, PDDL keyword
renaming and clash checks, names gringo cannot read refused.

Regenerate the golden files after an intended change of the output with
``.venv/bin/python -m pytest -m golden --remake-golden tests/core`` (every pin) and review the diff.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import clingo
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pddl import parse_domain

from execplain.reasoning import ExecutionModel, export
from execplain.rules.asp import AspWriter, model_program
from execplain.rules.errors import ExportError, SpecError
from execplain.rules.learn import Literal, ModePreconditions
from execplain.rules.pddl import PDDL_KEYWORDS, PddlWriter
from execplain.rules.spec import spec_from_dict

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "tests" / "golden"
SHIPPED = ("drawer_handle", "fridge_handle", "pull_cup")
FORMATS = {"asp": "lp", "pddl": "pddl", "text": "txt"}


@pytest.mark.golden
@pytest.mark.parametrize("fmt", sorted(FORMATS))
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_models_match_their_golden_files(name, fmt, remake_golden):
    model = ExecutionModel.load(ROOT / "service" / "seed_data" / "models" / f"{name}.json")
    text = export(model, fmt)
    path = GOLDEN / f"{name}.{FORMATS[fmt]}"
    if remake_golden:
        path.write_text(text, encoding="utf-8")
    assert text == path.read_text(encoding="utf-8"), f"{path.name} differs; see this module's docstring to regenerate"


@pytest.mark.golden
@pytest.mark.parametrize("name", SHIPPED)
def test_golden_programs_ground_and_golden_domains_parse(name, tmp_path):
    ctl = clingo.Control(["--warn=none"])
    ctl.add("base", [], (GOLDEN / f"{name}.lp").read_text())
    ctl.ground([("base", [])])
    assert ctl.solve().satisfiable
    (action,) = parse_domain(str(GOLDEN / f"{name}.pddl")).actions
    assert action.name in {"grasp-handle", "pull"}


def spec_with(relations: list[dict], modes: list[str] | None = None) -> object:
    """A free one-parameter action with the given relations (and optionally a mode relation)."""
    doc = {
        "name": "act",
        "kind": "free",
        "context": [{"name": "c", "size": 1}],
        "parameters": [{"name": "p", "low": -1, "high": 1}],
        "features": [{"name": "f", "parameter": "p"}],
        "relations": relations,
    }
    if modes:
        doc["mode"] = {"name": "q", "expr": "c", "cuts": [float(i) for i in range(len(modes) - 1)], "values": modes}
    return spec_from_dict(doc)


def boolean(name: str) -> dict:
    return {"name": name, "expr": "p", "op": "<", "threshold": 0.0}


def ordinal(name: str, values: list[str]) -> dict:
    return {"name": name, "expr": "p", "cuts": [float(i) / 10 for i in range(len(values) - 1)], "values": values}


def learned(spec, values: dict[str, object]) -> dict[str, ModePreconditions]:
    lits = tuple(Literal(r, v, 1.0, 0.0, 5) for r, v in values.items())
    return {m: ModePreconditions(m, 10, 5, lits, ()) for m in spec.modes}


def test_pddl_keywords_are_renamed_and_the_domain_parses(tmp_path):
    spec = spec_with([boolean("and"), boolean("at"), ordinal("duration", ["start", "end"]), boolean("define")])
    writer = PddlWriter(spec, learned(spec, {"and": True, "at": False, "duration": "end"}))
    assert writer.name("relation", "and") == "r-and" and writer.name("relation", "at") == "r-at"
    assert writer.name("value", "duration", "end") == "duration-end"  # not a keyword once joined with its value
    assert not set(writer.predicates) & PDDL_KEYWORDS
    (tmp_path / "d.pddl").write_text(writer.domain())
    assert "(r-and)" in str(parse_domain(str(tmp_path / "d.pddl")).actions)


def test_pddl_name_clashes_get_distinct_names():
    # a_b (boolean) and a = b (ordinal) both spell a-b; aB and ab differ only by case; relation
    # mode_x and the predicate of mode x both spell mode-x
    spec = spec_with([boolean("a_b"), ordinal("a", ["b", "c"]), boolean("aB"), boolean("ab"), boolean("mode_x")], modes=["x", "y"])
    writer = PddlWriter(spec, learned(spec, {"a_b": True, "a": "b", "aB": False, "ab": True}))
    assert len(set(writer.predicates)) == len(writer.predicates) == 8
    assert writer.name("relation", "a_b") == "a-b" and writer.name("value", "a", "b") == "a-b-2"
    assert writer.name("mode", "x") == "mode-x-2" and writer.name("relation", "mode_x") == "mode-x"
    assert {writer.name("relation", "aB"), writer.name("relation", "ab")} == {"ab", "ab-2"}
    text = writer.domain()
    assert "(a-b) (a-b-2) (a-c) (ab) (ab-2) (mode-x) (mode-x-2) (mode-y)" in text
    assert PddlWriter(spec, learned(spec, {"a_b": True})).domain() == PddlWriter(spec, learned(spec, {"a_b": True})).domain()


names = st.sampled_from(
    sorted(
        [
            "and",
            "at",
            "or",
            "over",
            "start",
            "end",
            "either",
            "object",
            "number",
            "a_b",
            "a",
            "ab",
            "aB",
            "mode_m",
            "mode",
            "when",
            "forall",
            "x_y",
            "x",
        ]
    )
)


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
@settings(max_examples=15, deadline=None)
@given(rel_names=st.lists(names, min_size=1, max_size=8, unique=True))
def test_every_pddl_identifier_is_unique_and_no_keyword(rel_names, tmp_path_factory):
    rels = [boolean(n) if i % 2 else ordinal(n, ["b", "c"]) for i, n in enumerate(rel_names)]
    spec = spec_with(rels, modes=["m", "n"])
    first = spec.relations[0]
    writer = PddlWriter(spec, learned(spec, {first.name: first.json_value(1)}))
    ids = [i.lower() for i in writer.predicates] + [writer.action]
    assert len(set(ids)) == len(ids) and not set(ids) & PDDL_KEYWORDS
    path = tmp_path_factory.mktemp("pddl") / "d.pddl"
    path.write_text(writer.domain())
    parse_domain(str(path))


def test_pddl_without_a_learned_mode_is_a_clear_error():
    spec = spec_with([boolean("above")])
    with pytest.raises(ExportError, match="no mode"):
        PddlWriter(spec, {}).domain()


def test_asp_refuses_a_keyword_name():
    """A spec read from JSON refuses the name already (SpecError); one built in Python around the
    validation is still refused by the writer rather than written as an unparsable program."""
    with pytest.raises(SpecError, match="ASP keyword"):
        spec_with([boolean("not")])
    spec = spec_with([boolean("fine")])
    with pytest.raises(ExportError, match="'not'"):
        model_program(dataclasses.replace(spec, name="not"), learned(spec, {"fine": True}))


def test_asp_writer_is_deterministic_and_grounds(drawer_model):
    writer = AspWriter(drawer_model.spec, drawer_model.preconditions, object_name="drawer_handle", entropy_threshold=0.1)
    assert (
        writer.program()
        == drawer_model.program
        == AspWriter(drawer_model.spec, dict(drawer_model.preconditions), object_name="drawer_handle", entropy_threshold=0.1).program()
    )
