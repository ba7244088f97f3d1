"""The panda world through the registry: the CLI, collection and experiments, determinism."""

from __future__ import annotations

import inspect
import json
from pathlib import Path

import pytest

from execplain.rules.errors import InputError
from execplain.service.cli import build_parser, main
from execplain.service.schemas import ExecuteRequest, ExperimentRequest
from execplain.sim.collect import collect
from execplain.sim.experiment import ExperimentSettings, run_experiment
from execplain.sim.protocol import make_trial, run_trial
from execplain.sim.scenarios import DEFAULT_WORLD, SCENARIO_NAMES, WORLD_NAMES, WORLDS


def _comparable(result):  # type: ignore[no-untyped-def]
    doc = result.to_json()
    for key in ("seconds", "workers"):
        doc.pop(key)
    episodes = [e.experience for e in result.train] + [
        e.experience for m in ("before", "r_minus", "r_plus", "guided") for e in result.evaluation[m]
    ]
    return doc, episodes


def test_the_registry_offers_the_panda_world() -> None:
    assert {"floating", "panda"} <= set(WORLD_NAMES)


def test_the_panda_is_the_default_world_of_the_cli_the_rest_schemas_and_the_library() -> None:
    """A caller that names no world gets the robot; ``floating`` only when asked for."""
    assert DEFAULT_WORLD == "panda" and [w.name for w in WORLDS.values() if w.to_json()["default"]] == ["panda"]
    parser = build_parser()
    assert parser.parse_args(["experiment", "drawer_handle"]).world == "panda"
    assert parser.parse_args(["collect", "drawer_handle", "--episodes", "1", "--out", "x.jsonl"]).world == "panda"
    assert parser.parse_args(["experiment", "drawer_handle", "--world", "floating"]).world == "floating"
    assert ExperimentRequest(scenario="pull_cup").world == "panda"
    assert ExecuteRequest(scenario="pull_cup").world is None  # an episode runs in its model's world, else the default
    assert ExperimentSettings().world == "panda"
    for function in (collect, make_trial):
        assert inspect.signature(function).parameters["world"].default == "panda", function.__name__


@pytest.mark.slow  # a loop over every scenario of the registry
@pytest.mark.parametrize("scenario", SCENARIO_NAMES)
def test_every_scenario_runs_in_the_panda_world(scenario: str) -> None:
    trial = make_trial(scenario, 0, "eval", 1, world="panda")
    episode = run_trial(trial)
    d = episode.diagnostics
    assert d["world"] == "panda" and {"ik_error_m", "estimate_error_m", "contacts", "reason"} <= set(d)
    assert episode.experience["action"] == ("pull" if scenario.startswith("pull") else "grasp_handle")
    assert episode.severity in ("none", "failure", "severe")


def test_the_panda_context_is_the_cameras_not_the_floating_estimate() -> None:
    floating = make_trial("drawer_handle", 0, "eval", 0, world="floating")
    panda = make_trial("drawer_handle", 0, "eval", 0, world="panda")
    assert panda.context != floating.context and set(panda.context) == set(floating.context)
    assert make_trial("pull_cup", 0, "eval", 0, world="panda").context == make_trial("pull_cup", 0, "eval", 0, world="floating").context


@pytest.mark.slow
def test_panda_results_do_not_depend_on_the_number_of_workers() -> None:
    one = run_experiment("drawer_handle", ExperimentSettings(n_train=10, n_eval=3, seed=1, workers=1, world="panda"), snapshots=False)
    two = run_experiment("drawer_handle", ExperimentSettings(n_train=10, n_eval=3, seed=1, workers=2, world="panda"), snapshots=False)
    assert _comparable(one) == _comparable(two)
    assert one.to_json()["world"] == "panda"


@pytest.mark.slow
def test_panda_collection_on_ray_equals_the_local_pool() -> None:
    ray = pytest.importorskip("ray")
    local = collect("pull_cup", 4, seed=2, workers=2, world="panda").experiences
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        on_ray = collect("pull_cup", 4, seed=2, executor="ray", world="panda").experiences
    finally:
        ray.shutdown()
    assert json.dumps(on_ray) == json.dumps(local)


def test_an_unknown_world_is_an_input_error_naming_world() -> None:
    with pytest.raises(InputError) as err:
        collect("pull_cup", 1, world="moon")
    assert err.value.field == "world"


@pytest.mark.parametrize("command", [["experiment", "pull_cup"], ["collect", "pull_cup", "--episodes", "1", "--out", "x.jsonl"]])
def test_the_cli_names_world_for_an_unknown_one(command: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main([*command, "--world", "moon"])
    assert exit_.value.code == 2 and "--world" in capsys.readouterr().err


def test_collect_writes_panda_experiences(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "e.jsonl"
    assert main(["collect", "fridge_handle", "--episodes", "2", "--world", "panda", "--out", str(out)]) == 0
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert len(rows) == 2 and all(r["object"] == "fridge_handle" for r in rows)
