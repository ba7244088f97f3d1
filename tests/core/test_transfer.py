"""Transfer to objects never seen: candidate scores (oracle), the choice, provenance, CLI."""

from __future__ import annotations

import hashlib
import json
import shutil
from fractions import Fraction
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from execplain.reasoning import TransferError, score_candidates, transfer_model
from execplain.reasoning.model import ExecutionModel
from execplain.reasoning.transfer import own_model, transfer_section
from execplain.rules.ontology import load_ontology
from execplain.service.cli import main
from execplain.service.store.seed import default_seed_dir
from tests.synthetic import grasp_experiences

ONTO = load_ontology()
SEED_MODELS = Path(str(resources.files("execplain.service") / "seed_data" / "models"))
SOURCES = {"drawer_handle": "d1", "fridge_handle": "f1", "cup": "c1"}
OVEN_CONTEXT = {"handle_min": [0.72, -0.27, 0.45], "handle_max": [0.90, 0.27, 0.56]}


@pytest.fixture(scope="module")
def seed_models() -> dict[str, ExecutionModel]:
    return {p.name: ExecutionModel.from_json(json.loads(p.read_text())) for p in sorted(SEED_MODELS.glob("*.json"))}


counts = st.tuples(st.integers(0, 30), st.integers(0, 30))


@settings(max_examples=200, deadline=None)
@given(
    st.sampled_from(["oven_handle", "cabinet_door_handle", "dishwasher_handle", "mug", "bowl", "glass"]),
    st.dictionaries(st.sampled_from(sorted(SOURCES)), counts),
    st.dictionaries(st.sampled_from(sorted(SOURCES)), counts),
)
def test_scores_and_ranking_match_an_exact_evaluation(target: str, outcomes: dict, history: dict) -> None:
    ranked = score_candidates(ONTO, target, SOURCES, outcomes=outcomes, history=history)
    cls = ONTO.classify(target)
    expected = {}
    for obj in SOURCES:
        sim = ONTO.similarity(cls, ONTO.classify(obj))
        if sim < 0.5:
            continue
        s, f = outcomes.get(obj, (0, 0))
        hs, hf = history.get(obj, (0, 0))
        expected[obj] = Fraction(sim) * Fraction(1 + s, 2 + s + f) * Fraction(1 + hs, 2 + hs + hf)
    assert [c.object for c in ranked] == sorted(expected, key=lambda o: (-expected[o], o))
    for c in ranked:
        assert c.score == pytest.approx(float(expected[c.object]))
        assert c.score == pytest.approx(c.similarity * c.expected_success * c.suitability)


def test_candidates_are_only_related_classes() -> None:
    assert {c.object for c in score_candidates(ONTO, "oven_handle", SOURCES)} == {"drawer_handle", "fridge_handle"}
    assert [c.object for c in score_candidates(ONTO, "mug", SOURCES)] == ["cup"]
    assert score_candidates(ONTO, "drawer_handle", {"drawer_handle": "x"}) == []


def test_the_ontology_proposes_and_outcomes_correct_the_choice() -> None:
    """Fridge is the oven's sibling (DoorHandle) and goes first; two failures hand over to the drawer."""
    first = score_candidates(ONTO, "oven_handle", SOURCES)
    assert first[0].object == "fridge_handle" and first[0].relation == "sibling"
    after = score_candidates(ONTO, "oven_handle", SOURCES, outcomes={"fridge_handle": (0, 2)})
    assert after[0].object == "drawer_handle"


def test_the_better_source_is_chosen_within_20_executions() -> None:
    """Bernoulli outcomes (seeded) with true success 0.9 for the drawer and 0.3 for the ontology's
    first pick, the fridge: in nearly every run every choice from the 21st on is the drawer."""
    rates = {"drawer_handle": 0.9, "fridge_handle": 0.3}
    settled = 0
    for seed in range(100):
        rng = np.random.default_rng(seed)
        outcomes = {o: [0, 0] for o in rates}
        chosen = []
        for _ in range(40):
            best = score_candidates(ONTO, "oven_handle", SOURCES, outcomes={o: tuple(c) for o, c in outcomes.items()})[0].object
            chosen.append(best)
            outcomes[best][0 if rng.random() < rates[best] else 1] += 1
        settled += all(c == "drawer_handle" for c in chosen[20:])
    assert settled >= 90


def test_outcome_counts_are_validated() -> None:
    with pytest.raises(Exception) as err:
        score_candidates(ONTO, "oven_handle", SOURCES, outcomes={"fridge_handle": (-1, 0)})
    assert getattr(err.value, "field", None) == "outcomes.fridge_handle"


def test_a_transferred_model_is_the_source_model_for_the_new_object(seed_models: dict) -> None:
    model = transfer_model("grasp_handle", "oven_handle", seed_models, ontology=ONTO, outcomes={"fridge_handle": (0, 3)})
    section = transfer_section(model)
    assert model.object_name == "oven_handle" and section is not None
    assert section["source"]["object"] == "drawer_handle" and section["source"]["model"] == "drawer_handle.json"
    assert section["similarity"] == pytest.approx(ONTO.similarity("OvenHandle", "DrawerHandle"))
    assert [c["object"] for c in section["candidates"]] == ["drawer_handle", "fridge_handle"]
    assert section["candidates"][1]["beta"] == {"alpha": 1.0, "beta": 4.0, "successes": 0, "failures": 3, "mean": 0.2}
    assert "'drawer_handle' is transferred" in section["explanation"] and "fridge_handle" in section["explanation"]
    source = seed_models["drawer_handle.json"]
    assert model.describe().split("\n", 1)[1] == source.describe().split("\n", 1)[1]
    # R and F come over unchanged: the same verdicts and predictions
    params = {"dx": -0.13, "dy": 0.0, "dz": 0.0}
    assert model.check(OVEN_CONTEXT, params).accepted == source.check(OVEN_CONTEXT, params).accepted
    assert np.allclose(model.predict(OVEN_CONTEXT, [params])[0], source.predict(OVEN_CONTEXT, [params])[0])
    again = ExecutionModel.from_json(json.loads(json.dumps(model.to_json())))
    assert transfer_section(again) == section and again.object_name == "oven_handle"


def test_no_related_model_is_a_transfer_error(seed_models: dict) -> None:
    with pytest.raises(TransferError) as err:
        transfer_model("pull", "drawer_handle", seed_models, ontology=ONTO)
    assert err.value.field == "object" and "cup" in err.value.message


def test_the_own_model_replaces_the_transfer_once_there_are_enough_experiences(seed_models: dict) -> None:
    transferred = transfer_model("grasp_handle", "oven_handle", seed_models, ontology=ONTO)
    records = grasp_experiences(60, seed=5)
    for r in records:
        r["object"] = "oven_handle"
    spec = transferred.spec
    assert own_model(spec, "oven_handle", records[:49], previous=transfer_section(transferred)) is None
    mine = own_model(spec, "oven_handle", records, previous=transfer_section(transferred))
    assert mine is not None and mine.success_model.X.shape[0] == 60
    section = transfer_section(mine)
    assert section["replaced_by_own_model"] is True and section["replaced"]["object"] == "fridge_handle"
    assert "replaces the model transferred from 'fridge_handle'" in section["explanation"]


@pytest.fixture
def models_dir(tmp_path: Path) -> Path:
    d = tmp_path / "models"
    shutil.copytree(SEED_MODELS, d)
    return d


def test_the_cli_writes_a_model_document_with_a_transfer_section(
    models_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "oven.json"
    assert (
        main(
            [
                "transfer",
                "--action",
                "grasp_handle",
                "--object",
                "oven_handle",
                "--models",
                str(models_dir),
                "--out",
                str(out),
                "--outcomes",
                '{"fridge_handle": [0, 4]}',
            ]
        )
        == 0
    )
    assert "the model of 'drawer_handle' is transferred" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["object"] == "oven_handle" and doc["transfer"]["source"]["object"] == "drawer_handle"
    assert {c["object"] for c in doc["transfer"]["candidates"]} == {"drawer_handle", "fridge_handle"}
    ctx = json.dumps(OVEN_CONTEXT)
    assert main(["sample", str(out), "--context", ctx, "--count", "2"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 2
    params = json.loads(lines[0])["parameters"]
    assert main(["explain", str(out), "--context", ctx, "--parameters", json.dumps(params)]) == 0
    assert capsys.readouterr().out.startswith("Accepted in mode default")
    assert main(["diagnose", str(out), "--context", ctx, "--parameters", json.dumps({"dx": 0.3, "dy": 0.0, "dz": 0.0})]) == 0
    assert "violated" in (text := capsys.readouterr().out) and "behind_x" in text  # 30 cm past the box: behind it


@pytest.mark.parametrize(
    "extra, field",
    [
        (["--object", "toaster"], "object"),
        (["--object", "oven_handle", "--ontology", "/nonexistent/x.ttl"], "ontology"),
        (["--object", "oven_handle", "--outcomes", "[1]"], "--outcomes"),
        (["--object", "oven_handle", "--min-similarity", "2"], "--min-similarity"),
    ],
)
def test_cli_errors_are_one_line_naming_the_field(
    models_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], field: str
) -> None:
    rc = main(["transfer", "--action", "grasp_handle", "--models", str(models_dir), "--out", str(tmp_path / "x.json"), *extra])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and f"error: {field}:" in err


def test_a_transferred_model_does_not_carry_the_sources_metadata_as_its_own():
    """The source's scenario and evaluation describe the source: they sit under transfer.source."""

    fridge = ExecutionModel.load(default_seed_dir() / "models" / "fridge_handle.json")
    drawer = ExecutionModel.load(default_seed_dir() / "models" / "drawer_handle.json")
    assert fridge.metadata  # the shipped model has its experiment's metadata
    moved = transfer_model("grasp_handle", "oven_handle", {"1": fridge, "2": drawer})
    assert set(moved.metadata) == {"transfer"}
    source = moved.metadata["transfer"]["source"]
    assert source["metadata"] == {"fridge_handle": fridge.metadata, "drawer_handle": drawer.metadata}[source["object"]]


def test_a_transferred_model_records_its_ontology_by_name_and_hash_not_path(seed_models) -> None:
    model = transfer_model("grasp_handle", "oven_handle", seed_models, ontology=ONTO)
    records = model.metadata["transfer"]["ontology"]
    assert [r["file"] for r in records] == [Path(p).name for p in ONTO.sources]
    assert all(r["sha256"] == hashlib.sha256(Path(p).read_bytes()).hexdigest() for r, p in zip(records, ONTO.sources))
    assert "/" not in json.dumps(records)
