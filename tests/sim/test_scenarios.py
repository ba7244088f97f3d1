"""The scenario registry: every layer offers its names, every scenario runs through every
acquisition, transfer and collection path (tiny budgets), and a new scenario is one entry."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pytest

from execplain import sim
from execplain.reasoning.acquire import AcquisitionSettings
from execplain.reasoning.model import learn_model
from execplain.rules.errors import InputError
from execplain.rules.relations import environment, features
from execplain.service.cli import build_parser, main
from execplain.service.schemas import ExecuteRequest, ExperimentRequest
from execplain.sim import scenarios as sim_scenarios
from execplain.sim.active import run_active_training, sampler_frame
from execplain.sim.collect import SAMPLER_NAMES, collect
from execplain.sim.experiment import ExperimentSettings, run_experiment
from execplain.sim.protocol import make_trial, prepare_scene, run_trial
from execplain.sim.scenarios import SCENARIO_NAMES, SCENARIOS, WORLD_NAMES, PullTraining, Scenario, ScenarioPlots, scenario, world
from execplain.sim.scenes import PullLayout
from execplain.sim.transfer_experiment import learn_sources, run_transfer_trials
from tests.synthetic import grasp_experiences, pull_experiences

TINY = AcquisitionSettings(bootstrap=2, candidates=32)  # active from the third episode on


def test_the_cli_and_the_rest_schema_offer_the_registrys_scenarios() -> None:
    commands = build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    for command in ("experiment", "collect"):
        (positional,) = [a for a in commands[command]._actions if a.dest == "scenario"]
        assert tuple(positional.choices) == SCENARIO_NAMES, command
    for schema in (ExecuteRequest, ExperimentRequest):
        properties = schema.model_json_schema()["properties"]
        assert tuple(properties["scenario"]["enum"]) == SCENARIO_NAMES
        # an episode's world may be left out (null: the model's own world); one name is a const
        world = next(w for w in properties["world"].get("anyOf", [properties["world"]]) if w.get("type") != "null")
        assert tuple(world.get("enum", [world.get("const")])) == WORLD_NAMES
    (world_flag,) = [a for a in commands["experiment"]._actions if a.dest == "world"]
    assert tuple(world_flag.choices) == WORLD_NAMES


def test_every_transfer_source_is_a_scenario_of_the_same_action() -> None:
    for entry in SCENARIOS.values():
        assert entry.name not in entry.sources
        assert all(SCENARIOS[s].action == entry.action for s in entry.sources), entry.name


@pytest.mark.parametrize("name", SCENARIO_NAMES)
def test_an_episode_is_of_the_scenarios_action_and_object(name: str) -> None:
    ep = run_trial(make_trial(name, 0, "train", 0, world="floating"))
    assert (ep.experience["action"], ep.experience["object"]) == (scenario(name).action, scenario(name).object)


@pytest.mark.parametrize("name", [n for n, s in SCENARIOS.items() if s.action == "pull"])
def test_every_pull_is_ranked_in_the_offset_from_the_nominal_pull_time(name: str) -> None:
    spec = scenario(name).spec()  # F's own features hold the offset (duration_offset); the frame keeps them
    ctx = {"object_position": np.array([[0.65, 0.0, 0.78], [0.35, 0.0, 0.78]]), "goal_position": np.array([[0.45, 0.0, 0.78]] * 2)}
    X = features(spec, environment(spec, {**ctx, "edge_distance": np.array([0.3, 0.3])}, np.array([[2.5], [1.0]])))
    np.testing.assert_allclose(sampler_frame(name, X)[:, 4], [0.5, 1.0])


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIO_NAMES)
def test_active_acquisition_runs_for_every_scenario(name: str) -> None:
    result = run_experiment(
        name,
        ExperimentSettings(
            n_train=10, n_eval=1, seed=3, acquisition="active", acquisition_settings=TINY, curve_block=5, curve_eval=1, world="floating"
        ),
        snapshots=False,
    )
    assert result.acquisition == "active" and len(result.train) == 10 and len(result.learning_curve) == 2
    assert all(e.experience["object"] == scenario(name).object for e in result.train)


@pytest.mark.parametrize("name", ["pull_mug", pytest.param("pull_bowl", marks=pytest.mark.slow)])
def test_the_cli_runs_active_acquisition_on_the_new_tableware(name: str, tmp_path: Path) -> None:
    args = [
        "experiment",
        name,
        "--world",
        "floating",
        "--acquisition",
        "active",
        "--train",
        "10",
        "--eval",
        "1",
        "--seed",
        "3",
        "--curve-every",
        "5",
        "--curve-eval",
        "1",
        "--out",
        str(tmp_path),
        "--no-progress",
    ]
    assert main(args) == 0
    assert (tmp_path / "results.json").is_file() and (tmp_path / "fig4_pull.png").is_file()


@pytest.fixture(scope="module")
def synthetic_models() -> dict[str, object]:
    """A model per action learned from the analytic teacher, for the model sampler."""
    return {
        "grasp_handle": learn_model(scenario("drawer_handle").spec(), grasp_experiences(60, seed=4), "drawer_handle"),
        "pull": learn_model(scenario("pull_cup").spec(), pull_experiences(60, seed=4), "cup"),
    }


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIO_NAMES)
def test_collect_runs_every_sampler_for_every_scenario(name: str, synthetic_models: dict[str, object]) -> None:
    for sampler in SAMPLER_NAMES:
        got = collect(name, 3, sampler=sampler, model=synthetic_models[scenario(name).action], seed=2, world="floating")
        assert len(got.experiences) == 3, sampler
        assert {e["object"] for e in got.experiences} == {scenario(name).object}, sampler


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIO_NAMES)
def test_transfer_runs_for_every_scenario(name: str) -> None:
    settings = ExperimentSettings(seed=2, n_train=12, n_eval=2, world="floating")
    models, training = learn_sources(name, settings)
    assert set(training) == set(scenario(name).sources)
    result = run_transfer_trials(name, models, settings)
    assert len(result.episodes) == 2 and set(result.chosen) <= {scenario(s).object for s in scenario(name).sources}


def test_unknown_names_are_input_errors_naming_their_field() -> None:
    with pytest.raises(InputError) as err:
        scenario("sofa")
    assert err.value.field == "scenario" and "drawer_handle" in str(err.value)
    with pytest.raises(InputError) as err:
        world("moon")
    assert err.value.field == "world"
    with pytest.raises(InputError) as err:
        prepare_scene("drawer_handle", 0, "train", 0, world="moon")
    assert err.value.field == "world"


def test_a_new_scenario_is_one_entry(monkeypatch: pytest.MonkeyPatch) -> None:
    glass = Scenario(
        "pull_glass",
        "pull",
        "glass",
        PullLayout(cup_radius=0.03, cup_height=0.12, cup_mass=0.2, friction=0.35),
        PullTraining(),
        ScenarioPlots.pull("glass"),
        sources=("pull_cup",),
    )
    monkeypatch.setattr(sim_scenarios, "SCENARIOS", MappingProxyType({**SCENARIOS, "pull_glass": glass}))
    scene, context = prepare_scene("pull_glass", 0, "train", 1, world="floating")
    assert scene.object == "glass" and set(context) == {"object_position", "goal_position", "edge_distance"}
    episodes = run_active_training("pull_glass", 0, 3, settings=TINY, world="floating")
    assert [e.experience["object"] for e in episodes] == ["glass"] * 3
    assert collect("pull_glass", 2, world="floating").experiences[0]["action"] == "pull"


def test_a_world_that_cannot_execute_an_action_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    grasp_only = replace(
        sim_scenarios.WORLDS["floating"],
        name="grasp_only",
        execute={"grasp_handle": sim_scenarios.WORLDS["floating"].execute["grasp_handle"]},
    )
    monkeypatch.setattr(sim_scenarios, "WORLDS", MappingProxyType({**sim_scenarios.WORLDS, "grasp_only": grasp_only}))
    with pytest.raises(InputError, match="cannot execute action 'pull'") as err:
        prepare_scene("pull_cup", 0, "train", 0, world="grasp_only")
    assert err.value.field == "world"


def test_the_sim_package_hands_on_every_name_it_lists() -> None:
    assert sorted(sim.__all__) == sorted(n for names in sim._EXPORTS.values() for n in names)
    assert all(getattr(sim, name) is not None for name in sim.__all__)
