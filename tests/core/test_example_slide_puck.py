"""The mixed-feature example of docs/examples/slide_puck, end to end through the CLI: learned
from experiences at four gaps, guided samples at gaps between them succeed by the example's own
teacher, and the model document lists F's features."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from execplain.service.cli import main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "examples" / "slide_puck"
TRAINING_GAPS = "0.3,0.5,0.7,0.9"
BETWEEN = (0.4, 0.6, 0.8)


def _generator():
    spec = importlib.util.spec_from_file_location("slide_puck_generate", EXAMPLE / "generate.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def slide_model(tmp_path_factory):
    d = tmp_path_factory.mktemp("slide")
    text = subprocess.run(
        [sys.executable, str(EXAMPLE / "generate.py"), "--n", "120", "--gaps", TRAINING_GAPS, "--seed", "0"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    (d / "slide.jsonl").write_text(text)
    os.environ["EXECPLAIN_ACTIONS_PATH"] = str(EXAMPLE)
    try:
        assert main(["learn", str(d / "slide.jsonl"), "--action", "slide_puck", "--out", str(d / "model.json")]) == 0
    finally:
        del os.environ["EXECPLAIN_ACTIONS_PATH"]
    return str(d / "model.json")


def test_the_training_gaps_are_four_and_none_is_between(slide_model):
    gaps = {e["context"]["gap"] for e in _generator().slide_experiences(120, [0.3, 0.5, 0.7, 0.9], 0)}
    assert gaps == {0.3, 0.5, 0.7, 0.9} and not gaps & set(BETWEEN)


@pytest.mark.parametrize("gap", BETWEEN)
def test_guided_samples_between_the_training_gaps_succeed_by_the_teacher(slide_model, capsys, gap):
    assert main(["sample", slide_model, "--context", json.dumps({"gap": gap}), "--count", "20", "--seed", "2"]) == 0
    speeds = np.asarray([json.loads(line)["parameters"]["speed"] for line in capsys.readouterr().out.splitlines()])
    assert speeds.shape == (20,)
    success, severe = _generator().teacher(np.full(20, gap), speeds, np.random.default_rng(5))
    assert success.sum() >= 15 and not severe.any(), (gap, speeds)


def test_the_model_document_lists_the_mixed_feature(slide_model):
    doc = json.loads(Path(slide_model).read_text())
    assert doc["success_model"]["features"][1] == {"name": "overshoot", "expr": "slide - gap", "unit": "m"}


def test_f_drivers_name_the_speed_short_of_the_mark(slide_model, capsys):
    assert main(["explain", slide_model, "--context", '{"gap": 0.6}', "--parameters", '{"speed": 1.27}', "--json"]) == 0
    e = json.loads(capsys.readouterr().out)
    drivers = e["success_check"]["drivers"]
    assert drivers and drivers[0]["parameter"] == "speed" and drivers[0]["gradient_per_length_scale"] > 0
