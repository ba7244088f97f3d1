"""No string changes what clingo verifies: names are refused at the edge by one rule, and every
writer quotes what it emits, so a name that reached it some other way (an old database row, a
hand-edited model file) still cannot add a rule, end a comment or break a parse.

Two walls, each tested on its own with generated strings: the name rule against an independent
oracle (1,000 strings per named field), and the ASP, PDDL and text writers with validation
bypassed (1,000 strings each), the ASP program checked by real clingo verdicts.
"""

from __future__ import annotations

import string
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pddl.parser.domain import DomainParser

from execplain.reasoning import ExecutionModel
from execplain.reasoning.verify import Checker
from execplain.rules.asp import model_program
from execplain.rules.errors import ExperienceError, InputError, ModelFormatError, SpecError
from execplain.rules.experiences import parse_experiences
from execplain.rules.names import NAME_MAX_CHARS, is_name
from execplain.rules.pddl import pddl_domain
from execplain.rules.spec import action_origin, load_action, spec_from_dict
from execplain.rules.words import describe_preconditions

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "service" / "seed_data" / "models"
EVIL = "drawer_handle\naccepted(C) :- cand(C).\n%"  # the reported injection, byte for byte
_ALLOWED = set(string.ascii_letters + string.digits + "_.-")
_FIRST = set(string.ascii_letters + string.digits)
# pieces of ASP, PDDL and line syntax, so generated strings hit the writers' edges often
_SYNTAX = [
    "\n",
    "\r",
    "\r\n",
    "%",
    "%*",
    "*%",
    ".",
    ":-",
    "(",
    ")",
    ";",
    "#show.",
    "accepted(C) :- cand(C).",
    "pre(default,above,true).",
    "\x00",
    "\x7f",
    "\u2028",
    "\u0085",
    '"',
    "'",
    "\\",
    " ",
    "drawer_handle",
    "é",
    "\U0001f916",
]
hostile = st.one_of(
    st.text(max_size=80),
    st.lists(st.sampled_from(_SYNTAX), max_size=8).map("".join),
    st.text(alphabet=st.sampled_from(sorted(_ALLOWED | set(" %.:-\n"))), min_size=1, max_size=NAME_MAX_CHARS + 4),
)


def oracle_is_name(s: str) -> bool:
    """The name rule, written out independently of rules.names' regular expression."""
    return 1 <= len(s) <= NAME_MAX_CHARS and s[0] in _FIRST and all(c in _ALLOWED for c in s) and bool(s.strip())


@pytest.fixture(scope="module")
def drawer() -> ExecutionModel:
    return ExecutionModel.load(MODELS / "drawer_handle.json")


@pytest.fixture(scope="module")
def pull() -> ExecutionModel:
    return ExecutionModel.load(MODELS / "pull_cup.json")


def _record(**extra: object) -> dict:
    return {
        "action": "grasp_handle",
        "context": {"handle_min": [0.7, -0.2, 0.5], "handle_max": [0.9, 0.2, 0.6]},
        "parameters": {"dx": -0.1, "dy": 0.0, "dz": 0.0},
        "success": True,
        **extra,
    }


# ---- the first wall: one rule for every name -------------------------------------------------------
@pytest.mark.parametrize("key", ["object", "source", "robot_id"])
@settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(s=hostile)
def test_a_named_field_takes_exactly_the_names(drawer, key, s):
    rec = _record(**{key: s})
    if oracle_is_name(s):
        assert len(parse_experiences(drawer.spec, [rec])) == 1
    else:
        with pytest.raises(ExperienceError) as err:
            parse_experiences(drawer.spec, [rec])
        assert err.value.field == f"experiences[0].{key}"
    assert is_name(s) == oracle_is_name(s)


def test_the_reported_injection_is_refused_everywhere_a_name_enters(drawer):
    with pytest.raises(ExperienceError, match="not allowed") as err:
        parse_experiences(drawer.spec, [_record(object=EVIL)])
    assert err.value.field == "experiences[0].object"
    with pytest.raises(InputError) as err2:  # learning for that object, the CLI's --object
        parse_experiences(drawer.spec, [_record(object="drawer_handle")], object_name=EVIL)
    assert err2.value.field == "object"
    doc = drawer.to_json()
    doc["object"] = EVIL
    with pytest.raises(ModelFormatError) as err3:  # a model file written by hand or by an older server
        ExecutionModel.from_json(doc)
    assert err3.value.field == "object"


@pytest.mark.parametrize("name", ["x\n", "grasp_handle\n", "a" * 65, "A", "1x", "x-y"])
def test_an_action_name_must_be_an_asp_constant_to_its_end(name):
    doc = {
        "name": name,
        "kind": "free",
        "context": [{"name": "c", "size": 1}],
        "parameters": [{"name": "p", "low": -1, "high": 1}],
        "features": [{"name": "f", "parameter": "p"}],
        "relations": [{"name": "r", "expr": "c + p", "op": "<", "threshold": 0}],
    }
    with pytest.raises(SpecError) as err:
        spec_from_dict(doc)
    assert err.value.field == "name"
    assert action_origin(name) is None
    with pytest.raises(Exception) as unknown:
        load_action(name)
    assert type(unknown.value).__name__ == "UnknownActionError"


# ---- the second wall: the writers, with validation bypassed ---------------------------------------


@pytest.fixture(scope="module")
def batch(pull):
    """Random qualitative states in every mode, and the clean program's verdicts on them."""
    rng = np.random.default_rng(7)
    spec = pull.spec
    states = np.stack([rng.integers(0, len(r.values), 400) for r in spec.relations], axis=1).astype(np.int8)
    # the learned literals of each mode, so that some states are accepted
    for m, mode in enumerate(spec.modes):
        for lit in pull.preconditions[mode].preconditions:
            j = [r.name for r in spec.relations].index(lit.relation)
            states[m * 200 : m * 200 + 100, j] = spec.relations[j].code_of(lit.value)
    modes = np.repeat(np.arange(len(spec.modes)), 400 // len(spec.modes))[:400]
    clean = Checker(spec, model_program(spec, pull.preconditions, object_name="cup"))
    verdict = clean.check(states, modes)
    assert verdict.accepted.any() and not verdict.accepted.all()
    return states, modes, verdict.accepted, [verdict.verdict(i) for i in range(len(states))]


@settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(s=hostile)
def test_no_object_name_changes_the_asp_program_outside_its_comment(pull, s):
    clean = model_program(pull.spec, pull.preconditions, object_name="cup").splitlines()
    written = model_program(pull.spec, pull.preconditions, object_name=s).splitlines(keepends=True)
    assert len(written) == len(clean)
    assert written[1].startswith("% action pull") and written[1].endswith("\n") and written[1].count("\n") == 1
    assert all(c.isprintable() and c.isascii() for c in written[1].rstrip("\n"))
    assert [w.rstrip("\n") for i, w in enumerate(written) if i != 1] == [c for i, c in enumerate(clean) if i != 1]


@pytest.mark.slow  # 150 programs grounded and solved
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(s=hostile)
def test_no_object_name_changes_clingos_verdicts(pull, batch, s):
    states, modes, accepted, verdicts = batch
    checker = Checker(pull.spec, model_program(pull.spec, pull.preconditions, object_name=s))  # grounds: it parses
    got = checker.check(states, modes)
    assert np.array_equal(got.accepted, accepted)
    assert [got.verdict(i) for i in range(len(states))] == verdicts


def test_the_reported_injection_no_longer_accepts_a_rejected_grasp(drawer):
    """The model of the report, with its object set past every check: clingo still rejects the grasp."""
    model = ExecutionModel.from_json(drawer.to_json())
    model.object_name = EVIL  # as if read from a row an older server stored
    context = {"handle_min": [0.78, -0.24, 0.5], "handle_max": [0.95, 0.15, 0.61]}
    explanation = model.explain(context, {"dx": 0.3, "dy": 0.25, "dz": 0.3})
    assert not explanation.accepted
    assert explanation.to_json()["accepted"] is False
    assert (
        model.explain(context, {"dx": 0.3, "dy": 0.25, "dz": 0.3}).to_json()
        == drawer.explain(context, {"dx": 0.3, "dy": 0.25, "dz": 0.3}).to_json()
    )


@settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(s=hostile)
def test_no_object_name_changes_the_pddl_domain_or_the_text_outside_their_title(pull, s):
    clean = pddl_domain(pull.spec, pull.preconditions, "cup").split("\n")
    written = pddl_domain(pull.spec, pull.preconditions, s).split("\n")
    assert len(written) == len(clean) and written[1:] == clean[1:]
    assert written[0].startswith("; execplain: learned preconditions of pull") and "\r" not in written[0]
    assert all(c.isprintable() and c.isascii() for c in written[0])
    text_clean = describe_preconditions(pull.spec, pull.preconditions, "cup").split("\n")
    text = describe_preconditions(pull.spec, pull.preconditions, s).split("\n")
    assert len(text) == len(text_clean) and text[1:] == text_clean[1:] and all(c.isprintable() for c in text[0])


@pytest.fixture(scope="module")
def clean_domain(pull):
    return DomainParser()(pddl_domain(pull.spec, pull.preconditions, "cup"))


@pytest.mark.slow
@settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)  # each example parses a program: few examples
@given(s=hostile)
def test_every_pddl_domain_parses_whatever_the_object_name(pull, clean_domain, s):
    assert DomainParser()(pddl_domain(pull.spec, pull.preconditions, s)) == clean_domain
