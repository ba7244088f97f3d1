"""The paper's F, as the authors' code fits it: the same hyperparameters, means and stds as
scikit-learn's GaussianProcessRegressor(kernel=C(1.0, (0.1, 100)) * RBF(1.0, (1e-2, 1e2))) on the
same features; Algorithm 2's spread at a training point is almost zero, as published."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel

from execplain.reasoning import ExecutionModel, learn_model
from execplain.rules import read_experiences
from execplain.rules.errors import InputError
from execplain.rules.experiences import parse_experiences
from execplain.rules.relations import environment, features
from execplain.rules.spec import paper_action
from tests.serving import ROOT

SEED = ROOT / "service" / "seed_data" / "experiences.jsonl"


@pytest.fixture(scope="module", params=[("grasp_handle", "drawer_handle"), ("pull", "cup")])
def case(request):
    action, obj = request.param
    records = [e for e in read_experiences(SEED) if e["action"] == action and e.get("object") == obj]
    return paper_action(action), obj, records  # the paper's F on the paper's features, as the experiments run it


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")  # the bounds the authors chose bind for pulling
def test_the_paper_gp_is_the_authors_regressor(case):
    spec, obj, records = case
    model = learn_model(spec, records, obj, paper_gp=True)

    data = parse_experiences(spec, records)
    X = features(spec, environment(spec, data.context, data.parameters))
    oracle = GaussianProcessRegressor(kernel=ConstantKernel(1.0, (0.1, 100)) * RBF(1.0, (1e-2, 1e2))).fit(X, data.success.astype(float))
    F = model.success_model
    assert F.constant == pytest.approx(oracle.kernel_.k1.constant_value, rel=1e-9)
    assert np.allclose(F.length_scale, oracle.kernel_.k2.length_scale, rtol=1e-9)
    probe = X[::5] + np.random.default_rng(0).normal(0, 0.02, X[::5].shape)
    mean, std = oracle.predict(probe, return_std=True)
    ours_mean, ours_std = F.predict(probe, clip=False)
    assert np.allclose(ours_mean, mean, atol=1e-6) and np.allclose(ours_std, std, atol=1e-5)
    assert float(np.max(F.train_std)) < 1e-3  # x ~ N(x_hat, std(x_hat)) stays at the training point
    assert model.metadata["success_model"]["fit"] == "paper"
    again = ExecutionModel.from_json(json.loads(json.dumps(model.to_json())))  # the reload check holds
    assert again.metadata["success_model"]["alpha"] == 1e-10


def test_execplains_f_is_recorded_as_such_and_options_do_not_mix(case):
    spec, obj, records = case
    assert learn_model(spec, records, obj).metadata["success_model"] == {"fit": "execplain"}
    with pytest.raises(InputError) as err:
        learn_model(spec, records, obj, paper_gp=True, noise=0.01)
    assert err.value.field == "paper_gp"
    with pytest.raises(InputError):
        learn_model(spec, records, obj, paper_gp="yes")  # type: ignore[arg-type]


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
def test_learn_paper_gp_on_the_command_line(tmp_path):
    out = tmp_path / "m.json"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "execplain.service.cli",
            "learn",
            str(SEED),
            "--action",
            "pull",
            "--object",
            "cup",
            "--out",
            str(out),
            "--paper-gp",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert json.loads(out.read_text())["metadata"]["success_model"]["fit"] == "paper"
    bad = subprocess.run(
        [
            sys.executable,
            "-m",
            "execplain.service.cli",
            "learn",
            str(SEED),
            "--action",
            "pull",
            "--out",
            str(out),
            "--paper-gp",
            "--noise",
            "0.01",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2 and "--paper-gp" in bad.stderr
