"""The object ontology: shipped classes, object names to classes, Wu-Palmer, user extensions, bad files."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from execplain.rules.ontology import THING, Ontology, OntologyError, class_name_of, load_ontology

SHIPPED = load_ontology(include_default=True)
CLASSES = sorted(SHIPPED.parents)
PREFIX = (
    "@prefix : <https://example.org/kitchen#> .\n@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
    "@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .\n"
    "@prefix o: <https://execplain.org/ontology/objects#> .\n"
)


def depth_oracle(onto: Ontology, cls: str) -> int:
    """Breadth-first distance to a root, + 2 (owl:Thing is depth 1, a root depth 2)."""
    frontier, d = {cls}, 0
    while True:
        if any(not onto.parents[c] for c in frontier):
            return d + 2
        frontier = {p for c in frontier for p in onto.parents[c]}
        d += 1


def test_the_shipped_ontology_holds_the_issue_classes() -> None:
    handles = {"DrawerHandle", "FridgeHandle", "OvenHandle", "DishwasherHandle", "CabinetDoorHandle"}
    assert all("Handle" in SHIPPED.ancestors(c) for c in handles)
    assert all("Drinkware" in SHIPPED.ancestors(c) for c in ("Cup", "Mug", "Glass"))
    assert "Bowl" in SHIPPED.parents and "Drinkware" not in SHIPPED.ancestors("Bowl")


@pytest.mark.parametrize(
    "name, cls",
    [
        ("oven_handle", "OvenHandle"),
        ("cabinet_door_handle", "CabinetDoorHandle"),
        ("cup", "Cup"),
        ("Mug", "Mug"),
        ("coffee_mug", "Mug"),
        ("drinking_glass", "Glass"),
    ],
)
def test_object_names_map_by_spelling_or_label(name: str, cls: str) -> None:
    assert SHIPPED.classify(name) == cls


def test_an_unknown_object_is_an_error_naming_it() -> None:
    with pytest.raises(OntologyError) as err:
        SHIPPED.classify("toaster")
    assert err.value.field == "object" and "'Toaster'" in err.value.message


def test_wu_palmer_of_siblings_and_cousins() -> None:
    # Thing 1 > PhysicalObject 2 > FurniturePart 3 > Handle 4 > DoorHandle 5 > OvenHandle 6
    assert SHIPPED.similarity("OvenHandle", "FridgeHandle") == pytest.approx(2 * 5 / 12)
    assert SHIPPED.similarity("OvenHandle", "DrawerHandle") == pytest.approx(2 * 4 / 11)
    assert SHIPPED.similarity("Mug", "Cup") > SHIPPED.similarity("Bowl", "Cup") > SHIPPED.similarity("Bowl", "DrawerHandle")


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(CLASSES), st.sampled_from(CLASSES))
def test_wu_palmer_matches_an_independent_evaluation(a: str, b: str) -> None:
    common = (SHIPPED.ancestors(a) & SHIPPED.ancestors(b)) - {THING}
    lca_depth = max((depth_oracle(SHIPPED, c) for c in common), default=1)
    expected = 1.0 if a == b else 2 * lca_depth / (depth_oracle(SHIPPED, a) + depth_oracle(SHIPPED, b))
    assert SHIPPED.similarity(a, b) == pytest.approx(expected)
    assert SHIPPED.similarity(a, b) == pytest.approx(SHIPPED.similarity(b, a))
    assert 0 < SHIPPED.similarity(a, b) <= 1 and (SHIPPED.similarity(a, b) == 1) == (a == b)


def test_class_name_of_spells_camel_case() -> None:
    assert class_name_of("dishwasher_handle") == "DishwasherHandle" and class_name_of("cup") == "Cup"


def test_users_extend_the_ontology_by_environment(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    extra = tmp_path / "kitchen.ttl"
    extra.write_text(PREFIX + ':ToasterHandle a owl:Class ; rdfs:subClassOf o:DoorHandle ; rdfs:label "toaster" .\n')
    monkeypatch.setenv("EXECPLAIN_ONTOLOGY", str(tmp_path))
    onto = load_ontology()
    assert onto.classify("toaster") == "ToasterHandle"
    assert onto.similarity("ToasterHandle", "OvenHandle") == pytest.approx(onto.similarity("FridgeHandle", "OvenHandle"))
    assert str(extra) in onto.sources


@pytest.mark.parametrize(
    "text, problem",
    [
        (":A a owl:Class ; rdfs:subClassOf <unterminated", "not valid Turtle: line"),
        (":A a owl:Class ; rdfs:subClassOf :B .\n:B a owl:Class ; rdfs:subClassOf :A .", "cycle through"),
        (':A rdfs:label "x" .', "no owl:Class found"),
        (':Glass2 a owl:Class ; rdfs:label "coffee_mug" .', "label 'coffee_mug'"),
    ],
)
def test_bad_ontology_files_name_the_file_and_the_problem(tmp_path: Path, text: str, problem: str) -> None:
    bad = tmp_path / "bad.ttl"
    bad.write_text(PREFIX + text + "\n")
    with pytest.raises(OntologyError) as err:
        load_ontology([bad])
    assert err.value.field == "ontology" and str(bad) in err.value.message and problem in err.value.message


def test_a_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(OntologyError, match="no such ontology file"):
        load_ontology([tmp_path / "nope.ttl"])
