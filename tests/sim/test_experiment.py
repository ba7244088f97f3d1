"""The experiment runner end to end (Algorithm 1 + the four evaluations)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from execplain.reasoning.model import ExecutionModel
from execplain.rules.errors import InputError
from execplain.service.cli import main
from execplain.service.jobs import NOT_SETTINGS
from execplain.service.schemas import ExperimentRequest
from execplain.sim.experiment import ExperimentSettings, run_experiment
from execplain.sim.scenarios import PAPER_SCENARIOS


def _comparable(result):  # type: ignore[no-untyped-def]
    doc = result.to_json()
    doc.pop("seconds")
    doc.pop("workers")
    episodes = [e.experience for e in result.train] + [
        e.experience for m in ("before", "r_minus", "r_plus", "guided") for e in result.evaluation[m]
    ]
    return doc, episodes


@pytest.mark.slow
def test_results_do_not_depend_on_the_number_of_workers() -> None:
    one = run_experiment("drawer_handle", ExperimentSettings(n_train=20, n_eval=6, seed=3, workers=1, world="floating"), snapshots=False)
    two = run_experiment("drawer_handle", ExperimentSettings(n_train=20, n_eval=6, seed=3, workers=2, world="floating"), snapshots=False)
    assert _comparable(one) == _comparable(two)


@pytest.mark.slow
def test_the_cli_writes_the_public_results_contract(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    argv = ["experiment", "pull_cup", "--world", "floating", "--train", "30", "--eval", "10", "--seed", "2"]
    rc = main([*argv, "--out", str(out), "--no-progress"])
    assert rc == 0
    printed = capsys.readouterr().out
    assert "Before learning" in printed and "R+ opt" in printed and "guided" in printed and "Learned preconditions" in printed
    doc = json.loads((out / "results.json").read_text())
    assert doc["scenario"] == "pull_cup" and doc["seed"] == 2
    assert set(doc["sampling_fallbacks"]) == {"r_minus", "r_plus", "guided"}
    assert all(0 <= n <= 10 for n in doc["sampling_fallbacks"].values())
    for method in ("before", "r_minus", "r_plus", "guided"):
        assert set(doc[method]) >= {"trials", "successes", "severe"}
        assert doc[method]["trials"] == 10
        assert 0 <= doc[method]["severe"] <= 10 - doc[method]["successes"]
    assert isinstance(doc["seconds"], float)
    for mode, literals in doc["preconditions"].items():
        assert mode in ("short", "long")
        assert all(set(lit) == {"relation", "value"} for lit in literals)
    lines = (out / "experiences.jsonl").read_text().splitlines()
    assert len(lines) == 30
    record = json.loads(lines[0])
    assert set(record) == {"action", "object", "context", "parameters", "success", "severity", "source", "seed"}
    assert record["source"] == "sim" and record["object"] == "cup"
    assert json.loads((out / "model.json").read_text())["action"] == "pull"
    assert (out / "fig4_pull.png").stat().st_size > 1000
    assert (out / "snapshots" / "train-000.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


PAPER_PRECONDITIONS = {
    "drawer_handle": {
        "default": {
            "centered_z": True,
            "in_front_of_x": True,
            "centered_x": False,
            "in_front_of_y": False,
            "behind_x": False,
            "behind_y": False,
            "above": False,
            "below": False,
        }
    },
    "fridge_handle": {
        "default": {
            "centered_y": True,
            "in_front_of_x": True,
            "centered_x": False,
            "in_front_of_y": False,
            "behind_x": False,
            "behind_y": False,
            "above": False,
            "below": False,
        }
    },
}
_PULL = {
    "centered_y": True,
    "centered_z": True,
    "in_front_of_x": False,
    "in_front_of_y": False,
    "behind_y": False,
    "above": False,
    "below": False,
}
PAPER_PRECONDITIONS["pull_cup"] = {
    "short": {**_PULL, "duration": "short"},
    "long": {**_PULL, "duration": "long", "behind_x": True, "centered_x": False},
}


@pytest.mark.slow
@pytest.mark.parametrize("scenario", PAPER_SCENARIOS)
def test_the_default_seeds_training_learns_the_papers_preconditions(scenario: str) -> None:
    """Sec. IV's learned models from the protocol's 50 training episodes of seed 0. (The methods'
    ranking over seeds is a measurement, not an invariant: bench/bench_methods.py.)"""
    result = run_experiment(scenario, ExperimentSettings(n_train=50, n_eval=0, seed=0, world="floating"), snapshots=False)
    learned = {mode: {lit["relation"]: lit["value"] for lit in lits} for mode, lits in result.preconditions.items()}
    assert learned == PAPER_PRECONDITIONS[scenario]


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["drawer_handle", "pull_cup"])
def test_r_plus_differs_from_r_minus_only_where_verification_rejected(scenario: str) -> None:
    """Common random numbers: R- and R+ draw the same candidates (the "sample" stream), so R+ keeps
    R-'s parameters unless R rejects them; every R+ and guided sample satisfies R."""
    result = run_experiment(scenario, ExperimentSettings(n_train=20, n_eval=8, seed=3, world="floating"), snapshots=False)
    model = ExecutionModel.from_json(result.model_json)
    for minus, plus, guided in zip(*(result.evaluation[m] for m in ("r_minus", "r_plus", "guided"))):
        context = plus.experience["context"]
        assert minus.experience["context"] == context == guided.experience["context"]  # the same scene
        if plus.experience["parameters"] != minus.experience["parameters"]:
            assert not model.check(context, minus.experience["parameters"]).accepted
    for method in ("r_plus", "guided"):  # R's verdict (clingo's): explain also weighs F and the severe risk
        fallbacks = result.fallbacks[method]
        accepted = [model.check(e.experience["context"], e.experience["parameters"]).accepted for e in result.evaluation[method]]
        assert sum(accepted) >= len(accepted) - fallbacks, method


def test_bad_arguments_are_input_errors_naming_the_argument() -> None:
    bad = [
        ({"n_train": 0}, "n_train"),
        ({"n_eval": -1}, "n_eval"),
        ({"workers": 0}, "workers"),
        ({"acquisition": "greedy"}, "acquisition"),
        ({"executor": "slurm"}, "executor"),
        ({"address": "auto"}, "address"),
        ({"curve_block": -1}, "curve_block"),
        ({"curve_eval": 0}, "curve_eval"),
        ({"world": "moon"}, "world"),
        ({"seed": -1}, "seed"),
    ]
    for kwargs, field in bad:
        with pytest.raises(InputError) as err:
            ExperimentSettings(**{"n_train": 2, "n_eval": 1, **kwargs})  # type: ignore[arg-type]
        assert err.value.field == field, kwargs
    with pytest.raises(InputError) as err:
        run_experiment("sofa")
    assert err.value.field == "scenario"


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["--train", "0"], "--train"),
        (["--eval", "-1"], "--eval"),
        (["--workers", "0"], "--workers"),
        (["--curve-every", "-1"], "--curve-every"),
        (["--curve-eval", "0"], "--curve-eval"),
        (["--address", "auto"], "--address"),
    ],
)
def test_the_cli_names_the_flag_of_a_bad_argument(argv: list[str], flag: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["experiment", "drawer_handle", "--out", str(tmp_path / "run"), *argv]) == 2
    assert f"execplain: error: {flag}: " in capsys.readouterr().err
    assert not (tmp_path / "run").exists()  # refused before anything ran


def test_progress_callback_counts_every_episode():
    seen = []
    run_experiment(
        "drawer_handle",
        ExperimentSettings(n_train=6, n_eval=2, seed=5, world="floating"),
        snapshots=False,
        on_progress=lambda d, t: seen.append((d, t)),
    )
    assert seen[-1] == (14, 14) and [d for d, _ in seen] == list(range(1, 15))  # 6 training + 4 methods x 2


def test_experiment_settings_are_frozen_and_round_trip_through_json() -> None:
    settings = ExperimentSettings(n_train=7, seed=4, noise=0.01, world="floating", workers=2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        settings.seed = 5  # type: ignore[misc]
    assert ExperimentSettings.from_json(settings.to_json()) == settings
    assert settings.but(seed=5).seed == 5 and settings.seed == 4
    with pytest.raises(InputError) as err:
        settings.but(n_eval=-1)
    assert err.value.field == "n_eval"
    with pytest.raises(InputError) as err:
        ExperimentSettings.from_json({"n_train": 3, "episodes": 3})
    assert err.value.field == "episodes"


def test_the_rest_experiment_request_is_experiment_settings_plus_scenario_and_record() -> None:
    """The REST job passes every other field of its request on as a setting, with the same default."""
    request = ExperimentRequest.model_fields
    defaults = ExperimentSettings()
    assert set(request) - set(NOT_SETTINGS) <= {f.name for f in dataclasses.fields(ExperimentSettings)}
    for name in set(request) - set(NOT_SETTINGS):
        assert request[name].default == getattr(defaults, name), name
