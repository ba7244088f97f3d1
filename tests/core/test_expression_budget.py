"""An expression is printable ASCII (no control, separator or compatibility character folded by
Python's parser into another name), and a spec's expressions together hold at most
SPEC_LIMITS["expression_nodes"] syntax-tree nodes: both refused naming the field."""

from __future__ import annotations

import json
import unicodedata
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from execplain.rules.errors import SpecError
from execplain.rules.expressions import compile_expression
from execplain.rules.spec_check import SPEC_LIMITS, validate_spec

SPEC = json.loads((Path(__file__).parents[2] / "rules" / "specs" / "grasp_handle.json").read_text())


def _with_definitions(definitions: dict[str, str]) -> dict[str, Any]:
    return {**SPEC, "name": "budgeted", "definitions": {**SPEC.get("definitions", {}), **definitions}}


@given(ch=st.characters(exclude_characters=[chr(c) for c in range(0x20, 0x7F)]), at=st.integers(0, 2))
def test_a_character_outside_printable_ascii_is_refused_naming_it(ch: str, at: int) -> None:
    source = ["d" + ch + "x", "dx + d" + ch + "y", "dx + dy" + ch][at]
    with pytest.raises(SpecError, match=f"U\\+{ord(ch):04X}") as caught:
        compile_expression(source, "definitions.reach")
    assert caught.value.field == "definitions.reach"


@pytest.mark.parametrize("ch", ["\uff44", "\u00e9", "\u2028", "\x1b", "\u00b2", "\ufb01"])
def test_the_characters_the_parser_would_fold_or_pass_on_are_refused(ch: str) -> None:
    folded = unicodedata.normalize("NFKC", ch)
    with pytest.raises(SpecError):
        compile_expression(f"d{ch}x" if folded != ch else f"dx{ch}", "features[0].expr")


def test_the_shipped_specs_use_a_tenth_of_the_expression_budget() -> None:
    validate_spec(SPEC)  # loads
    nodes = sum(compile_expression(src, "d").size for src in SPEC.get("definitions", {}).values())
    assert nodes < SPEC_LIMITS["expression_nodes"] / 10


def test_a_spec_over_the_expression_budget_is_refused_naming_the_definition_that_crosses_it() -> None:
    term = " + ".join(["dx * dy"] * 20)
    size = compile_expression(term, "d").size
    fits = (SPEC_LIMITS["expression_nodes"] - 400) // size
    validate_spec(_with_definitions({f"big{i}": term for i in range(fits)}))
    with pytest.raises(SpecError, match=str(SPEC_LIMITS["expression_nodes"])) as caught:
        validate_spec(_with_definitions({f"big{i}": term for i in range(SPEC_LIMITS["expression_nodes"] // size + 1)}))
    assert caught.value.field.startswith("definitions.big")
