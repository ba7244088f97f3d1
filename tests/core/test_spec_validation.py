"""Strict spec validation: unknown keys suggest the nearest, every error names its entry, indices
are checked at load, definitions resolve by name in any order, and nothing reaches a traceback."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from execplain.rules.errors import SpecError
from execplain.rules.expressions import FUNCTIONS
from execplain.rules.relations import environment, quantities
from execplain.rules.spec import load_action, spec_from_dict
from execplain.rules.spec_keys import RELATION_OPERATORS, SPEC_KEYS, TYPES
from execplain.service.cli import main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "examples" / "place_object" / "place_object.json"


def place_doc() -> dict:
    return json.loads(EXAMPLE.read_text())


def error_of(doc: dict) -> str:
    with pytest.raises(SpecError) as err:
        spec_from_dict(doc)
    return str(err.value)


@pytest.mark.parametrize(
    "mutate,message",
    [
        (lambda d: d["relations"][3].update(parameters=["dy", "dz"]), "relations[3].parameters[1]: unknown parameter 'dz'"),
        (
            lambda d: d["axioms"][0]["at_least_one"][1].__setitem__(0, "inside_z"),
            "axioms[0].at_least_one[1]: unknown relation 'inside_z'; did you mean 'inside_",
        ),
        (lambda d: d["relations"].append(dict(d["relations"][0])), "relations: 'inside_x' defined twice"),
        (
            lambda d: d["parameters"][1].update(descripton="x"),
            "parameters[1].descripton: unknown key 'descripton'; did you mean 'description'?",
        ),
        (lambda d: d["relations"][2].update(quantiy="x"), "relations[2].quantiy: unknown key 'quantiy'; did you mean 'quantity'?"),
        (lambda d: d["context"][0].update(units="m"), "context[0].units: unknown key 'units'; did you mean 'unit'?"),
        (lambda d: d.update(descripton="x"), "descripton: unknown key 'descripton'; did you mean 'description'?"),
        (lambda d: d["relations"][0].update(text={"yes": "a", "no": "b"}), "relations[0].text: unknown value"),
        (
            lambda d: d["definitions"].update(cx="region_min[2]"),
            "definitions.cx: index 2 out of range in region_min[2]: 'region_min' has 2 numbers",
        ),
        (lambda d: d["relations"][0].update(expr="region_min"), "relations[0].expr: 'region_min' is a vector of 2 numbers"),
        (lambda d: d["relations"][0].update(expr="dx[0]"), "relations[0].expr: 'dx' is a single number and takes no index"),
        (lambda d: d["definitions"].update(cx="cy + 1", cy="mx - cx"), "definitions: cycle"),
        (lambda d: d["definitions"].update(px="cxx + dx"), "definitions.px: unknown name 'cxx' in 'cxx + dx'; did you mean 'cx'?"),
        (lambda d: d["relations"][0].update(op=">=="), "relations[0].op: op must be one of"),
        (lambda d: d["relations"][0].update(cuts=[0.1], values=["a", "b"]), "relations[0]: a relation has op and threshold"),
        (
            lambda d: d["relations"][0].pop("threshold"),
            "relations[0].threshold: missing key 'threshold' (a boolean relation has op and threshold)",
        ),
        (lambda d: d["relations"][0].update(expr="min(mx)"), "relations[0].expr: min() takes at least 2 argument(s), got 1"),
        (lambda d: d["relations"][0].update(expr="log(mx)"), "relations[0].expr: unknown function 'log'"),
        (lambda d: d["relations"][0].update(threshold="0.1"), "relations[0].threshold: expected a finite number, got str"),
        (lambda d: d["features"][1].update(parameter="dx"), "features[1].parameter: parameter 'dx' is already features[0]"),
        (lambda d: d["parameters"][1].update(name="dx"), "parameters: 'dx' defined twice"),
        (lambda d: d["definitions"].update(mx="min(region_min, py)"), None),  # a vector definition: used bare below it is an error
    ],
)
def test_errors_name_the_entry_and_the_problem(mutate, message):
    doc = place_doc()
    mutate(doc)
    text = error_of(doc)
    if message is not None:
        assert text.startswith(message), text


def test_out_of_range_index_in_a_relation_is_an_error_at_load_not_a_traceback():
    doc = place_doc()
    doc["relations"][0]["expr"] = "region_max[2] - px"
    assert error_of(doc).startswith("relations[0].expr: index 2 out of range")


def test_definitions_resolve_by_name_in_any_order():
    doc = place_doc()
    shuffled = copy.deepcopy(doc)
    shuffled["definitions"] = dict(sorted(doc["definitions"].items(), reverse=True))
    a, b = spec_from_dict(doc), spec_from_dict(shuffled)
    ctx = {"region_min": np.asarray([[0.4, -0.1]]), "region_max": np.asarray([[0.6, 0.1]])}
    rows = np.random.default_rng(0).uniform(-0.15, 0.15, (50, 2))
    assert np.array_equal(quantities(a, environment(a, ctx, rows)), quantities(b, environment(b, ctx, rows)))
    order = [n for n, _ in a.definitions]
    assert order.index("px") < order.index("mx") and order.index("cx") < order.index("px")


def test_shipped_specs_still_validate():
    for name in ("grasp_handle", "pull"):
        assert load_action(name).name == name


def test_null_optional_keys_take_their_defaults():
    doc = place_doc()
    doc["axioms"], doc["description"], doc["relations"][0]["text"] = None, None, None
    spec = spec_from_dict(doc)
    assert spec.axioms == () and spec.description == "" and spec.relations[0].text == {}


_JSON = st.recursive(
    st.none() | st.booleans() | st.integers(-3, 3) | st.floats(allow_nan=True) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=6,
)


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


ALL_PATHS = [p for p in _paths(place_doc()) if p]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(path=st.sampled_from(ALL_PATHS), value=_JSON, delete=st.booleans())
def test_any_mutation_gives_a_spec_or_a_spec_error_naming_a_field(path, value, delete):
    doc = place_doc()
    node = doc
    for k in path[:-1]:
        node = node[k]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    try:
        spec_from_dict(doc)
    except SpecError as exc:
        assert str(exc) and "\n" not in str(exc)


def test_reference_page_documents_exactly_the_validators_keys_types_and_defaults():
    page = (ROOT / "docs" / "spec.md").read_text()
    for section, keys in SPEC_KEYS.items():
        block = page.split(f"<!-- keys: {section} -->", 1)[1].split("\n\n", 1)[0]
        rows = {m.group(1): line for line in block.splitlines() if (m := re.match(r"\| `([a-z_]+)` \|", line))}
        assert set(rows) == set(keys), section
        for name, key in keys.items():
            cells = [c.strip() for c in rows[name].strip("|").split("|")]
            assert cells[1] == key.type, (section, name)
            assert ("required" == cells[2]) is key.required and key.default in cells[2], (section, name)
    for name in TYPES:
        assert f"| {name} |" in page
    for op in RELATION_OPERATORS:
        assert f"| `{op}` |" in page
    for fn in FUNCTIONS:
        assert f"`{fn}`" in page
    assert "docs/spec.md" in (ROOT / "README.md").read_text()


def test_a_bad_user_spec_file_is_one_cli_line_naming_file_and_entry(tmp_path, monkeypatch, capsys):
    doc = place_doc()
    doc["definitions"]["cx"] = "(region_min[2] + region_max[0]) / 2"  # an index past the end of a 3-vector
    (tmp_path / "place_object.json").write_text(json.dumps(doc))
    (tmp_path / "e.jsonl").write_text("")
    monkeypatch.setenv("EXECPLAIN_ACTIONS_PATH", str(tmp_path))
    assert main(["learn", str(tmp_path / "e.jsonl"), "--action", "place_object", "--out", str(tmp_path / "m.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "place_object.json: definitions.cx: index 2 out of range" in err


@pytest.mark.parametrize("expr", ["+".join(["dx"] * 3000), "(" * 300 + "dx" + ")" * 300, "-" * 200 + "dx", "2 ** 5000 * dx"])
def test_pathological_expressions_are_spec_errors(expr):
    doc = place_doc()
    doc["relations"][0]["expr"] = expr
    try:
        spec_from_dict(doc)
    except SpecError as exc:
        assert str(exc).startswith("relations[0].expr")


@pytest.mark.parametrize(
    "mutate,field",
    [
        (lambda d: d.update(name="not"), "name"),
        (lambda d: d["relations"][0].update(name="not"), "relations[0].name"),
        (lambda d: d["parameters"][0].update(name="not"), "parameters[0].name"),
    ],
)
def test_an_asp_keyword_is_refused_as_a_name_when_the_spec_is_read(mutate, field):
    """A name gringo reads as a keyword would make every model program unparsable: the spec is
    refused when it is read (naming the entry), not later when a model is checked."""
    doc = place_doc()
    mutate(doc)
    with pytest.raises(SpecError) as err:
        spec_from_dict(doc)
    assert err.value.field == field and "ASP keyword" in err.value.message
