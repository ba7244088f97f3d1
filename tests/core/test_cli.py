"""The public CLI contract: learn, rules, sample, check, and one clear line on bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from execplain.reasoning.model import ExecutionModel
from execplain.reasoning.sample import sample_parameters
from execplain.reasoning.samplers import sampler_for
from execplain.service.cli import main
from execplain.service.store.seed import default_seed_dir
from tests.conftest import drawer_context
from tests.synthetic import grasp_experiences, pull_experiences


def write_jsonl(path, records):
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    return str(path)


@pytest.fixture(scope="module")
def drawer_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    exps = write_jsonl(d / "e.jsonl", grasp_experiences(80, seed=21) + grasp_experiences(30, vertical=True, seed=22))
    model = str(d / "m.json")
    assert main(["learn", exps, "--action", "grasp_handle", "--object", "drawer_handle", "--out", model]) == 0
    return model


def test_learn_prints_preconditions_in_words(tmp_path, capsys):
    exps = write_jsonl(tmp_path / "p.jsonl", pull_experiences(100, seed=1))
    assert main(["learn", exps, "--action", "pull", "--out", str(tmp_path / "m.json")]) == 0
    out = capsys.readouterr().out
    assert "mode short" in out and "duration = short" in out and "mode long" in out and "behind_x" in out
    doc = json.loads((tmp_path / "m.json").read_text())
    assert doc["modes"]["long"]["preconditions"] and doc["object"] is None


def test_object_filter(drawer_file):
    doc = json.loads(open(drawer_file).read())
    assert doc["n_experiences"] == 80 and doc["object"] == "drawer_handle"


def test_rules_prints_the_asp_program(drawer_file, capsys):
    assert main(["rules", drawer_file]) == 0
    out = capsys.readouterr().out
    assert "pre(default,centered_z,true)." in out and "checker_version(1)." in out


def test_sample_prints_json_lines(drawer_file, capsys):
    assert main(["sample", drawer_file, "--context", json.dumps(drawer_context()), "--count", "4", "--seed", "2"]) == 0
    lines = [json.loads(l) for l in capsys.readouterr().out.splitlines()]
    assert (
        len(lines) == 4
        and set(lines[0]) == {"parameters", "mode", "success_mean", "success_std", "severe_risk", "method"}
        and lines[0]["method"] == "guided"
    )
    assert set(lines[0]["parameters"]) == {"dx", "dy", "dz"} and lines[0]["mode"] == "default"
    assert main(["sample", drawer_file, "--context", json.dumps(drawer_context()), "--count", "4", "--seed", "2", "--no-verify"]) == 0


def test_sample_trace_file_lists_rejections(drawer_file, tmp_path, capsys):
    trace = tmp_path / "trace.jsonl"
    assert main(["sample", drawer_file, "--context", json.dumps(drawer_context()), "--count", "20", "--trace", str(trace)]) == 0
    rows = [json.loads(l) for l in trace.read_text().splitlines()]
    summary = rows[-1]["summary"]
    assert summary["rejected"] == len(rows) - 1 > 0 and summary["candidates"] == 20 + summary["rejected"]
    assert all(r["reasons"] for r in rows[:-1])
    assert summary["method"] == "guided"
    by_literal = [r for r in rows[:-1] if r["violated"]]
    assert by_literal and all(isinstance(v["expected"], bool) for r in by_literal for v in r["violated"])
    by_f = [r for r in rows[:-1] if r["success"]]
    assert by_f and all(r["success"]["tau"] == 0.5 and r["success"]["drivers"] for r in by_f)


def test_the_guided_ranking_flags_give_the_python_apis_samples(drawer_file, capsys):
    ctx = json.dumps(drawer_context())
    model = ExecutionModel.from_json(json.loads(open(drawer_file).read()))
    for flags, options in (
        ([], {}),
        (["--robust-step", "0", "--beyond-data"], {"robust_step": 0.0, "within_data": False}),
        (["--robust-step", "1"], {"robust_step": 1.0}),
    ):
        assert main(["sample", drawer_file, "--context", ctx, "--count", "5", "--seed", "3", *flags]) == 0
        got = [json.loads(line)["parameters"] for line in capsys.readouterr().out.splitlines()]
        want = sample_parameters(model, drawer_context(), sampler_for(**options), count=5, seed=3)
        assert got == [s.parameters for s in want.samples], flags
    assert main(["sample", drawer_file, "--context", ctx, "--robust-step", "-1"]) == 2
    assert "--robust-step" in capsys.readouterr().err
    assert main(["sample", drawer_file, "--context", ctx, "--method", "r_plus", "--beyond-data"]) == 2
    assert "--beyond-data" in capsys.readouterr().err


def test_sample_method_flag_and_its_contradictions(drawer_file, capsys):
    ctx = json.dumps(drawer_context())
    assert main(["sample", drawer_file, "--context", ctx, "--method", "r_plus", "--count", "2"]) == 0
    assert all(json.loads(l)["method"] == "r_plus" for l in capsys.readouterr().out.splitlines())
    assert main(["sample", drawer_file, "--context", ctx, "--method", "guided", "--no-verify"]) == 2
    assert "--no-verify" in capsys.readouterr().err
    assert main(["sample", drawer_file, "--context", ctx, "--method", "best"]) == 2
    assert "method" in capsys.readouterr().err


def test_check_reports_violations(drawer_file, capsys):
    assert (
        main(["check", drawer_file, "--context", json.dumps(drawer_context()), "--parameters", '{"dx": -0.12, "dy": 0, "dz": 0.04}']) == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["accepted"] is False and out["mode"] == "default"
    assert {"relation": "above", "expected": False, "actual": True} in out["violated"]
    assert main(["check", drawer_file, "--context", json.dumps(drawer_context()), "--parameters", '{"dx": -0.12, "dy": 0, "dz": 0}']) == 0
    assert json.loads(capsys.readouterr().out) == {"accepted": True, "mode": "default", "violated": [], "out_of_bounds": []}
    assert main(["check", drawer_file, "--context", json.dumps(drawer_context()), "--parameters", '{"dx": -5, "dy": 0, "dz": 0}']) == 0
    assert json.loads(capsys.readouterr().out)["out_of_bounds"] == ["dx"]


@pytest.mark.parametrize(
    "argv_tail,message",
    [
        (["check", "--context", "{}", "--parameters", "{}"], "context.handle_min: missing context field"),
        (["check", "--context", json.dumps(drawer_context()), "--parameters", '{"dx": 0, "dy": 0}'], "missing ['dz']"),
        (
            ["check", "--context", '{"handle_min": [0, 0], "handle_max": [1, 1, 1]}', "--parameters", '{"dx": 0, "dy": 0, "dz": 0}'],
            "expected 3 numbers",
        ),
        (
            ["check", "--context", json.dumps(drawer_context()), "--parameters", '{"dx": NaN, "dy": 0, "dz": 0}'],
            "NaN is not a finite number",
        ),
        (
            ["check", "--context", json.dumps(drawer_context()), "--parameters", '{"dx": true, "dy": 0, "dz": 0}'],
            "parameters.dx: expected a number, got true",
        ),
        (["sample", "--context", "{not json"], "--context: invalid JSON"),
    ],
)
def test_bad_input_exits_nonzero_with_one_line(drawer_file, capsys, argv_tail, message):
    argv = [argv_tail[0], drawer_file] + argv_tail[1:]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and err.startswith("execplain: error:")


def test_learn_errors(tmp_path, capsys):
    empty = write_jsonl(tmp_path / "empty.jsonl", [])
    failures = write_jsonl(tmp_path / "f.jsonl", [e for e in grasp_experiences(30, seed=1) if not e["success"]])
    bad = tmp_path / "bad.jsonl"
    bad.write_text(json.dumps(grasp_experiences(1)[0]) + "\n{oops\n")
    nan = tmp_path / "nan.jsonl"
    nan.write_text(json.dumps(grasp_experiences(1)[0]).replace('"dx": ', '"dx": NaN, "_": ') + "\n")
    binary = tmp_path / "bin.jsonl"
    binary.write_bytes(b"\xff\xfe garbage\n")
    lines = tmp_path / "lines.jsonl"
    good = grasp_experiences(3, seed=1)
    lines.write_text("\n\n" + "".join(json.dumps(r) + "\n" for r in good[:2]) + json.dumps({**good[2], "severity": "awful"}) + "\n")
    out = str(tmp_path / "m.json")
    cases = [
        (["learn", str(binary), "--action", "grasp_handle", "--out", out], "bin.jsonl:1: not UTF-8"),
        (["learn", str(lines), "--action", "grasp_handle", "--out", out], "lines.jsonl:5: severity: expected one of"),
        (["learn", str(lines), "--action", "grasp_handle", "--object", "nothing", "--out", out], "is of object 'nothing'"),
        (["learn", empty, "--action", "grasp_handle", "--out", out], "no experiences"),
        (["learn", failures, "--action", "grasp_handle", "--out", out], "failures"),
        (["learn", str(bad), "--action", "grasp_handle", "--out", out], "bad.jsonl:2: malformed JSON"),
        (["learn", str(nan), "--action", "grasp_handle", "--out", out], "nan.jsonl:1: malformed JSON"),
        (["learn", empty, "--action", "juggle", "--out", out], "unknown action 'juggle'"),
        (["learn", str(tmp_path / "missing.jsonl"), "--action", "grasp_handle", "--out", out], "No such file"),
    ]
    for argv, message in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert message in err and len(err.splitlines()) == 1, err


@pytest.mark.slow  # a subprocess
def test_console_script_runs(drawer_file):
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "execplain.service.cli",
            "check",
            drawer_file,
            "--context",
            json.dumps(drawer_context()),
            "--parameters",
            '{"dx": -0.12, "dy": 0, "dz": 0}',
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 0 and json.loads(out.stdout)["accepted"] is True


def test_learn_errors_name_the_flag(tmp_path, capsys):
    """Core errors about learn's arguments name the command line's flags, once."""

    data = str(default_seed_dir() / "experiences.jsonl")
    out = str(tmp_path / "m.json")
    assert main(["learn", data, "--action", "grasp_handle", "--object", "spaceship", "--out", out]) == 2
    assert capsys.readouterr().err.startswith("execplain: error: --object: ")
    assert main(["learn", data, "--action", "grasp_handle", "--entropy-threshold", "-1", "--out", out]) == 2
    assert capsys.readouterr().err.strip() == "execplain: error: --entropy-threshold: must be positive, got -1.0"
