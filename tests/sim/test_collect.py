"""Collection and experiments on Ray give the local pool's results for the same seed."""

from __future__ import annotations

import json

import pytest

from execplain.reasoning import learn_model
from execplain.rules.spec import load_action
from execplain.sim.collect import SAMPLERS, collect
from execplain.sim.experiment import ExperimentSettings, run_experiment
from tests.synthetic import grasp_experiences

ray = pytest.importorskip("ray")
pytestmark = pytest.mark.slow  # a local Ray starts for these: the full lane runs them (docs/contributing.md)


@pytest.fixture(scope="module", autouse=True)
def local_ray():
    """One local Ray for the module (its start takes seconds and some hundred MB)."""
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_ray_collection_equals_the_local_pool():
    local = collect("pull_cup", 6, seed=3, workers=2, world="floating").experiences
    on_ray = collect("pull_cup", 6, seed=3, executor="ray", world="floating").experiences
    assert json.dumps(on_ray) == json.dumps(local)
    assert len(local) == 6 and all(e["action"] == "pull" for e in local)


def test_model_sampler_on_ray_equals_in_process():
    model = learn_model(load_action("grasp_handle"), grasp_experiences(80, seed=4), "drawer_handle")
    local = collect("drawer_handle", 4, sampler="model", model=model, seed=1, world="floating")
    on_ray = collect("drawer_handle", 4, sampler="model", model=model, seed=1, executor="ray", world="floating")
    assert json.dumps(on_ray.experiences) == json.dumps(local.experiences) and on_ray.fallbacks == local.fallbacks
    assert set(SAMPLERS) >= {"random", "model"}


@pytest.mark.slow
def test_experiment_on_ray_equals_the_local_pool():
    a = run_experiment("pull_cup", ExperimentSettings(n_train=20, n_eval=3, seed=0, workers=2, world="floating"), snapshots=False)
    b = run_experiment("pull_cup", ExperimentSettings(n_train=20, n_eval=3, seed=0, executor="ray", world="floating"), snapshots=False)
    assert a.counts == b.counts and a.preconditions == b.preconditions
    assert [e.experience for e in a.train] == [e.experience for e in b.train]
