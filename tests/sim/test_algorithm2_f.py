"""The paper's Algorithm 2 columns sample with the paper's F: x ~ N(x_hat, std_GP(x_hat)) with the
authors' regressor stays at its training points (std ~ 1e-5), with execplain's F it spreads; results.json says which."""

from __future__ import annotations

import numpy as np
import pytest

from execplain.rules.errors import InputError
from execplain.sim.experiment import ExperimentSettings, run_experiment


def _distance_to_training(result, method: str) -> np.ndarray:
    train = np.array([list(e.experience["parameters"].values()) for e in result.train])
    evals = np.array([list(e.experience["parameters"].values()) for e in result.evaluation[method]])
    return np.abs(evals[:, None, :] - train[None, :, :]).max(axis=2).min(axis=1)


@pytest.mark.slow
def test_the_algorithm2_columns_use_the_papers_f_and_say_so():
    paper = run_experiment("drawer_handle", ExperimentSettings(n_train=30, n_eval=6, seed=0, world="floating"), snapshots=False)
    ours = run_experiment(
        "drawer_handle", ExperimentSettings(n_train=30, n_eval=6, seed=0, algorithm2_f="execplain", world="floating"), snapshots=False
    )
    assert paper.to_json()["success_models"] == {"r_minus": "paper", "r_plus": "paper", "guided": "execplain"}
    assert ours.to_json()["success_models"] == {"r_minus": "execplain", "r_plus": "execplain", "guided": "execplain"}
    assert (_distance_to_training(paper, "r_minus") < 1e-3).all()  # the published spread: none to speak of
    assert (_distance_to_training(ours, "r_minus") > 1e-3).any()
    assert [e.experience for e in paper.evaluation["guided"]] == [e.experience for e in ours.evaluation["guided"]]  # guided untouched


def test_an_unknown_algorithm2_f_is_refused_naming_it():
    with pytest.raises(InputError) as err:
        run_experiment("drawer_handle", ExperimentSettings(n_train=1, n_eval=0, algorithm2_f="sklearn"))
    assert err.value.field == "algorithm2_f"
