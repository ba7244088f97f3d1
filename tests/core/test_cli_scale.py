"""``execplain update`` and ``execplain collect``: contract and one clear line on bad input."""

from __future__ import annotations

import json

from execplain.service.cli import main
from tests.synthetic import grasp_experiences


def write_jsonl(path, records):
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    return str(path)


def test_update_writes_a_new_version_and_leaves_the_old_one(tmp_path, capsys):
    old = str(tmp_path / "m1.json")
    assert (
        main(
            [
                "learn",
                write_jsonl(tmp_path / "a.jsonl", grasp_experiences(80, seed=1)),
                "--action",
                "grasp_handle",
                "--object",
                "drawer_handle",
                "--out",
                old,
            ]
        )
        == 0
    )
    before = open(old).read()
    new = str(tmp_path / "m2.json")
    assert main(["update", old, write_jsonl(tmp_path / "b.jsonl", grasp_experiences(40, seed=2)), "--out", new, "--refit", "never"]) == 0
    out = capsys.readouterr().out
    assert "120 experiences, +40" in out and "drift check" in out
    doc = json.loads(open(new).read())
    assert doc["n_experiences"] == 120 and doc["metadata"]["lineage"]["parent"] == old
    assert open(old).read() == before


def test_update_names_the_bad_line(tmp_path, capsys):
    old = str(tmp_path / "m1.json")
    assert main(["learn", write_jsonl(tmp_path / "a.jsonl", grasp_experiences(60, seed=1)), "--action", "grasp_handle", "--out", old]) == 0
    bad = tmp_path / "bad.jsonl"
    bad.write_text(json.dumps(grasp_experiences(1, seed=3)[0]) + "\n{not json\n")
    capsys.readouterr()
    assert main(["update", old, str(bad), "--out", str(tmp_path / "m2.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("execplain: error:") and "bad.jsonl" in err and "\n" not in err


def test_collect_model_sampler_needs_a_model(tmp_path, capsys):
    assert main(["collect", "drawer_handle", "--episodes", "2", "--sampler", "model", "--out", str(tmp_path / "c.jsonl")]) == 2
    assert "--model" in capsys.readouterr().err


def test_collect_address_needs_ray(tmp_path, capsys):
    assert main(["collect", "pull_cup", "--episodes", "2", "--address", "auto", "--out", str(tmp_path / "c.jsonl")]) == 2
    assert "--address" in capsys.readouterr().err
