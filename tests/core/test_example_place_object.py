"""The user-defined action of docs/examples/place_object, end to end through the CLI: the
README's commands run as written, and the model the CLI writes (sorted keys, so definitions out
of order) loads again and gives verified fixes and corrections."""

from __future__ import annotations

import json
import os
import re
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from execplain.reasoning.model import learn_model
from execplain.rules.spec import load_action
from execplain.service.cli import main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "examples" / "place_object"
CTX = {"region_min": [0.42, -0.08], "region_max": [0.58, 0.08]}


def _run_generator(out: Path, n: int = 150, seed: int = 0) -> Path:
    text = subprocess.run(
        [sys.executable, str(EXAMPLE / "generate.py"), "--n", str(n), "--seed", str(seed)], check=True, capture_output=True, text=True
    ).stdout
    out.write_text(text)
    return out


@pytest.fixture(scope="module")
def place_model(tmp_path_factory):
    d = tmp_path_factory.mktemp("place")
    data = _run_generator(d / "place.jsonl")
    os.environ["EXECPLAIN_ACTIONS_PATH"] = str(EXAMPLE)
    try:
        assert main(["learn", str(data), "--action", "place_object", "--out", str(d / "model.json")]) == 0
    finally:
        del os.environ["EXECPLAIN_ACTIONS_PATH"]
    return str(d / "model.json")


def _json_out(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_the_written_model_has_definitions_out_of_dependency_order_and_loads(place_model, capsys):
    doc = json.loads(Path(place_model).read_text())
    names = list(doc["spec"]["definitions"])
    assert names == sorted(names) and names.index("mx") < names.index("px")  # mx reads px, written before it
    assert main(["rules", place_model]) == 0
    assert "pre(default,inside_x,true)." in capsys.readouterr().out
    assert main(["export", place_model, "--format", "pddl"]) == 0


def test_fix_for_a_min_margin_moves_towards_the_region_and_is_accepted(place_model, capsys):
    e = _json_out(capsys, ["explain", place_model, "--context", json.dumps(CTX), "--parameters", '{"dx": 0.0, "dy": -0.09}', "--json"])
    assert not e["accepted"]
    fix = e["counterfactual"]
    assert fix is not None and fix["verified"] and fix["changed"]["dy"] > 0
    check = _json_out(capsys, ["check", place_model, "--context", json.dumps(CTX), "--parameters", json.dumps(fix["parameters"])])
    assert check["accepted"]


def test_diagnosis_of_a_violating_placement_finds_an_accepted_correction(place_model, capsys):
    r = _json_out(capsys, ["diagnose", place_model, "--context", json.dumps(CTX), "--parameters", '{"dx": 0.0, "dy": -0.075}', "--json"])
    assert r["method"] == "violation" and r["correction"] is not None
    check = _json_out(
        capsys, ["check", place_model, "--context", json.dumps(CTX), "--parameters", json.dumps(r["correction"]["parameters"])]
    )
    assert check["accepted"]


def test_samples_are_accepted_and_within_bounds(place_model, capsys):
    assert main(["sample", place_model, "--context", json.dumps(CTX), "--count", "5", "--seed", "1"]) == 0
    for line in capsys.readouterr().out.splitlines():
        params = json.loads(line)["parameters"]
        assert all(-0.15 <= v <= 0.15 for v in params.values())
        assert _json_out(capsys, ["check", place_model, "--context", json.dumps(CTX), "--parameters", json.dumps(params)])["accepted"]


def test_generator_is_seeded_and_labels_by_its_teacher_rule(tmp_path):
    a = _run_generator(tmp_path / "a.jsonl", n=40, seed=3).read_text()
    assert a == _run_generator(tmp_path / "b.jsonl", n=40, seed=3).read_text()
    for rec in map(json.loads, a.splitlines()):
        assert rec["action"] == "place_object" and rec["severity"] in ("none", "failure", "severe")
        assert rec["success"] == (rec["severity"] == "none")


def _bash_block(readme: Path) -> str:
    return re.search(r"```bash\n(.*?)```", readme.read_text(), re.S).group(1)


@pytest.mark.slow
def test_readme_commands_run_as_written(tmp_path):
    """The example README's bash block, in a scratch directory, with `execplain` and `python` the test's."""
    bindir = tmp_path / "bin"
    bindir.mkdir()
    for name, body in (
        ("execplain", f'exec "{sys.executable}" -m execplain.service.cli "$@"'),
        ("python", f'exec "{sys.executable}" "$@"'),
    ):
        path = bindir / name
        path.write_text(f"#!/bin/sh\n{body}\n")
        path.chmod(path.stat().st_mode | stat.S_IEXEC)
    script = "set -euo pipefail\n" + _bash_block(EXAMPLE / "README.md").replace("docs/examples/place_object", str(EXAMPLE))
    env = dict(os.environ, PATH=f"{bindir}{os.pathsep}{os.environ['PATH']}", PYTHONPATH=str(ROOT))
    done = subprocess.run(["bash", "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "Fix: change dy +4.0 cm (verified by clingo" in done.stdout
    assert "Correction: change dy" in done.stdout and "accepted by clingo" in done.stdout
    assert done.stderr == ""  # `execplain rules ... | head -20` closes the pipe: no error line


@pytest.mark.slow  # a subprocess
def test_a_closed_pipe_ends_the_cli_quietly_with_status_0(place_model):
    proc = subprocess.Popen(
        [sys.executable, "-m", "execplain.service.cli", "rules", place_model], stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT
    )
    proc.stdout.close()  # the reader is gone before anything is written (as `| head` after its lines)
    err = proc.stderr.read()
    assert proc.wait(timeout=120) == 0 and err == b""


def test_learn_settings_reach_the_fit(tmp_path, monkeypatch):
    monkeypatch.setenv("EXECPLAIN_ACTIONS_PATH", str(EXAMPLE))
    data = _run_generator(tmp_path / "p.jsonl", n=60, seed=2)
    out = tmp_path / "m.json"
    assert (
        main(
            [
                "learn",
                str(data),
                "--action",
                "place_object",
                "--out",
                str(out),
                "--noise",
                "0.05",
                "--seed",
                "9",
                "--entropy-threshold",
                "0.2",
            ]
        )
        == 0
    )
    records = [json.loads(line) for line in data.read_text().splitlines()]
    same = learn_model(load_action("place_object"), records, entropy_threshold=0.2, noise=0.05, random_state=9)
    assert json.loads(out.read_text())["success_model"] == json.loads(json.dumps(same.to_json()["success_model"]))
    assert main(["learn", str(data), "--action", "place_object", "--out", str(out), "--noise", "0"]) == 2
