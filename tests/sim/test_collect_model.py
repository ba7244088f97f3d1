"""``collect --sampler model``: a model of another action is refused (not a silent fallback),
and the scenes where the model finds no sample are reported as fallbacks."""

from __future__ import annotations

import json

import pytest

from execplain.reasoning import learn_model
from execplain.rules.errors import InputError, ModeNotLearnedError, SamplingError
from execplain.rules.spec import load_action, paper_action
from execplain.service.cli import main
from execplain.sim.collect import collect
from execplain.sim.protocol import episode_seed, make_trial
from tests.synthetic import grasp_experiences, pull_experiences


@pytest.fixture(scope="module")
def grasp_model():
    return learn_model(load_action("grasp_handle"), grasp_experiences(80, seed=4), "drawer_handle")


def test_a_model_of_another_action_is_refused(grasp_model, tmp_path, capsys):
    with pytest.raises(InputError) as err:
        collect("pull_cup", 3, sampler="model", model=grasp_model, world="floating")
    assert err.value.field == "model" and "grasp_handle" in str(err.value) and "pull" in str(err.value)
    path = tmp_path / "m.json"
    grasp_model.save(path)
    out = tmp_path / "c.jsonl"
    assert main(["collect", "pull_cup", "--episodes", "3", "--sampler", "model", "--model", str(path), "--out", str(out)]) == 2
    assert "--model" in capsys.readouterr().err and not out.exists()


@pytest.mark.slow  # a model sampled in every scene
def test_scenes_without_a_sample_are_reported_as_fallbacks(tmp_path, capsys):
    """Where the model finds no sample, the episode uses the training sampler and collect says
    which: a model learned from synthetic pulls, whose contexts are unlike the simulator's, finds
    none in some scenes."""
    model = learn_model(paper_action("pull"), pull_experiences(60, seed=2))
    got = collect("pull_cup", 12, sampler="model", model=model, seed=0, world="floating")
    assert len(got.experiences) == 12
    assert got.fallbacks == sorted(set(got.fallbacks)) and got.fallbacks
    # the fallbacks are exactly the scenes where sampling raised, checked independently
    expected = []
    for i in range(12):
        try:
            model.sample(
                make_trial("pull_cup", 0, "train", i, parameters={}, world="floating").context, count=1, seed=episode_seed(0, "guided", i)
            )
        except (ModeNotLearnedError, SamplingError):
            expected.append(i)
    assert got.fallbacks == expected
    path = tmp_path / "pull.json"
    model.save(path)
    out = tmp_path / "c.jsonl"
    argv = ["collect", "pull_cup", "--world", "floating", "--episodes", "12", "--sampler", "model", "--model", str(path)]
    assert main([*argv, "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert (f"in {len(expected)} of 12 scenes" in err) == bool(expected)
    assert [json.loads(line) for line in out.read_text().splitlines()] == got.experiences
