"""The new objects in PyBullet (oven and cabinet-door handles, mug and bowl) and the transfer experiment."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pytest

from execplain.service.cli import main
from execplain.sim import scenarios as sim_scenarios
from execplain.sim.executors import execute_grasp, execute_pull
from execplain.sim.perception import estimate_pull
from execplain.sim.protocol import make_trial, run_trial
from execplain.sim.scenarios import NEW_SCENARIOS, scenario

from .cases import handle_case, offset_parameters


def sample_scene(name: str, rng: np.random.Generator):
    return scenario(name).sample_scene(rng)


NEW_HANDLES = ("oven_handle", "cabinet_door_handle")


@pytest.mark.parametrize("kind", NEW_HANDLES)
def test_a_centred_grasp_opens_the_new_doors(kind: str, client: int) -> None:
    scene, ctx = handle_case(kind)
    ep = execute_grasp(scene, ctx, offset_parameters(scene, ctx, (0.0, 0.0, 0.0)), client=client)
    assert ep.success and ep.experience["object"] == kind
    assert ep.diagnostics["handle_travel"] > 0.05


@pytest.mark.parametrize("kind", NEW_HANDLES)
def test_driving_past_the_new_handles_is_severe(kind: str, client: int) -> None:
    scene, ctx = handle_case(kind)
    ep = execute_grasp(scene, ctx, offset_parameters(scene, ctx, (0.10, 0.0, 0.0)), client=client)
    assert ep.severity == "severe"


def test_the_new_handles_differ_in_size_height_and_orientation() -> None:
    rng = np.random.default_rng(0)
    drawer, oven, fridge, cabinet = (sample_scene(k, rng) for k in ("drawer_handle", "oven_handle", "fridge_handle", "cabinet_door_handle"))
    assert not oven.vertical and cabinet.vertical
    assert oven.handle.length > drawer.handle.length and cabinet.handle.length < fridge.handle.length

    def median_height(kind: str) -> float:
        return float(np.median([sample_scene(kind, rng).handle_center[2] for _ in range(100)]))

    assert median_height("oven_handle") < median_height("drawer_handle") - 0.1
    assert median_height("cabinet_door_handle") < median_height("fridge_handle") - 0.1


@pytest.mark.parametrize("scenario, name", [("pull_mug", "mug"), ("pull_bowl", "bowl")])
def test_the_pulled_objects_are_other_sizes_masses_and_frictions(scenario: str, name: str, client: int) -> None:
    scene = sample_scene(scenario, np.random.default_rng(1))
    cup = sample_scene("pull_cup", np.random.default_rng(1))
    assert scene.object == name and (scene.cup_radius, scene.cup_mass, scene.friction) != (cup.cup_radius, cup.cup_mass, cup.friction)
    ctx = estimate_pull(scene)
    ep = execute_pull(scene, ctx, {"duration": scene.distance / 0.10}, client=client)
    assert ep.experience["object"] == name and ep.experience["action"] == "pull"
    assert ep.severity != "severe"


@pytest.mark.parametrize("name", NEW_SCENARIOS)
def test_every_new_scenario_runs_like_the_others(name: str) -> None:
    ep = run_trial(make_trial(name, 0, "train", 0, world="floating"))
    assert ep.experience["object"] == scenario(name).object and ep.experience["action"] == scenario(name).action


@pytest.mark.slow
def test_experiment_transfer_writes_the_transfer_counts(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    rc = main(
        ["experiment", "oven_handle", "--world", "floating", "--transfer", "--train", "25", "--eval", "6", "--seed", "1"]
        + ["--out", str(out), "--no-progress"]
    )
    assert rc == 0
    printed = capsys.readouterr().out
    assert "Transfer to oven_handle" in printed and "transferred" in printed
    doc = json.loads((out / "results.json").read_text())
    t = doc["transfer"]
    assert set(t) >= {"trials", "successes", "severe", "source"} and t["trials"] == 6
    assert t["source"] in ("drawer_handle", "fridge_handle") and sum(t["choices"].values()) == 6
    assert 0 <= t["severe"] <= 6 - t["successes"]
    assert {"before", "guided"} <= set(doc)
    model = json.loads((out / "transfer_model.json").read_text())
    assert model["object"] == "oven_handle" and model["action"] == "grasp_handle_relative"
    assert model["metadata"]["transfer"]["source"]["object"] in ("drawer_handle", "fridge_handle")
    assert len((out / "transfer.jsonl").read_text().splitlines()) == 6


def test_transfer_needs_a_scenario_with_sources(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    lonely = replace(sim_scenarios.SCENARIOS["drawer_handle"], sources=())
    monkeypatch.setattr(sim_scenarios, "SCENARIOS", MappingProxyType({**sim_scenarios.SCENARIOS, "drawer_handle": lonely}))
    assert main(["experiment", "drawer_handle", "--transfer", "--no-progress"]) == 2
    assert "error: SCENARIO: scenario 'drawer_handle' names no transfer sources" in capsys.readouterr().err
