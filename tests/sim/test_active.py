"""Active acquisition in the simulated protocol: candidates follow the training sampler's
distribution, the bootstrap is the paper's random sampler, the experiment records the
acquisition and the learning curve, and the CLI exposes both."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from execplain.reasoning.acquire import AcquisitionSettings
from execplain.reasoning.model import learn_model
from execplain.rules.spec import load_action
from execplain.service.cli import main
from execplain.sim.active import ActiveSampler, active_parameters, run_active_training, training_candidates
from execplain.sim.collect import SAMPLER_NAMES, collect
from execplain.sim.experiment import run_experiment
from execplain.sim.protocol import prepare_scene, training_parameters


@pytest.mark.parametrize("scenario", ["drawer_handle", "fridge_handle", "pull_cup"])
def test_candidates_have_the_training_samplers_support_and_moments(scenario):
    _, context = prepare_scene(scenario, 0, "train", 3, world="floating")
    cand = training_candidates(scenario, context, np.random.default_rng(1), 4000)
    rng = np.random.default_rng(2)
    ref = np.asarray([list(training_parameters(scenario, context, rng).values()) for _ in range(4000)])
    assert cand.shape == ref.shape
    assert (cand.min(0) >= ref.min(0) - 0.02).all() and (cand.max(0) <= ref.max(0) + 0.02).all()
    np.testing.assert_allclose(cand.mean(0), ref.mean(0), atol=0.05 * np.ptp(ref, axis=0).max())


@pytest.mark.parametrize("margin", [0.0, 0.04])
def test_a_front_margin_only_widens_dx_towards_the_robot(margin):
    _, context = prepare_scene("drawer_handle", 0, "train", 3, world="floating")
    base = training_candidates("drawer_handle", context, np.random.default_rng(4), 3000, world="floating")
    wide = training_candidates("drawer_handle", context, np.random.default_rng(4), 3000, front_margin=margin, world="floating")
    np.testing.assert_array_equal(wide[:, 1:], base[:, 1:])  # dy, dz: the same draws
    assert wide[:, 0].max() <= 0.0 and wide[:, 0].min() <= base[:, 0].min() - 0.8 * margin
    if margin == 0.0:
        np.testing.assert_array_equal(wide, base)


def _drawer_records(context, n=24, seed=0):
    """Synthetic drawer experiences: success for dx in (-0.22, -0.1), severe at or behind the box centre."""
    rng = np.random.default_rng(seed)
    records = []
    for dx in np.linspace(-0.3, 0.05, n):
        params = {"dx": float(dx), "dy": float(rng.normal(0, 0.03)), "dz": float(rng.normal(0, 0.005))}
        ok, severe = -0.22 < dx < -0.1, dx > -0.05
        records.append(
            {
                "action": "grasp_handle",
                "object": "drawer_handle",
                "context": context,
                "parameters": params,
                "success": bool(ok),
                "severity": "severe" if severe else ("none" if ok else "failure"),
            }
        )
    return records


def test_on_policy_candidates_are_the_learned_models_guided_samples():
    """on_policy_from: from that episode on the pick is one of M's own guided samples (R accepts it, F >= tau there)."""
    _, context = prepare_scene("drawer_handle", 0, "train", 7, world="floating")
    records = _drawer_records(context)
    sampler = ActiveSampler("drawer_handle", AcquisitionSettings(criterion="straddle", on_policy_from=len(records)))
    assert (
        ActiveSampler("drawer_handle", AcquisitionSettings(on_policy_from=len(records) + 1)).on_policy_candidates(
            records, context, np.random.default_rng(0)
        )
        is None
    )
    policy = sampler.on_policy_candidates(records, context, np.random.default_rng(0))
    assert policy is not None and policy.shape == (64, 3)
    pick = sampler(records, context, np.random.default_rng(1))
    model = learn_model(load_action("grasp_handle"), records, object_name="drawer_handle")
    assert model.explain(context, pick).accepted
    assert float(model.success_model.predict(np.asarray([[pick["dx"], pick["dy"], pick["dz"]]]))[0][0]) >= 0.5 - 1e-3


def test_the_bootstrap_is_the_papers_random_sampler():
    _, context = prepare_scene("drawer_handle", 0, "train", 0, world="floating")
    sampler = ActiveSampler("drawer_handle", AcquisitionSettings(bootstrap=3))
    got = sampler([{}] * 2, context, np.random.default_rng(5))  # fewer than the bootstrap: never parsed
    assert got == training_parameters("drawer_handle", context, np.random.default_rng(5))


def test_active_parameters_avoid_the_severe_region_seen_so_far():
    """Synthetic drawer experiences: offsets at or behind the box centre were severe."""
    rng = np.random.default_rng(0)
    _, context = prepare_scene("drawer_handle", 0, "train", 7, world="floating")
    records = []
    for dx in np.linspace(-0.3, 0.05, 24):
        params = {"dx": float(dx), "dy": float(rng.normal(0, 0.03)), "dz": float(rng.normal(0, 0.005))}
        ok, severe = -0.22 < dx < -0.1, dx > -0.05
        records.append(
            {
                "action": "grasp_handle",
                "object": "drawer_handle",
                "context": context,
                "parameters": params,
                "success": bool(ok),
                "severity": "severe" if severe else ("none" if ok else "failure"),
            }
        )
    picks = [active_parameters(records, "drawer_handle", context, np.random.default_rng(s))["dx"] for s in range(5)]
    assert max(picks) < -0.05


@pytest.mark.slow
def test_an_active_experiment_records_acquisition_and_curve(tmp_path: Path):
    out = tmp_path / "run"
    r = run_experiment(
        "drawer_handle",
        n_train=12,
        n_eval=4,
        seed=1,
        snapshots=False,
        acquisition="active",
        curve_block=6,
        out=out,
        acquisition_settings=AcquisitionSettings(bootstrap=4),
        world="floating",
    )
    rnd = run_experiment("drawer_handle", n_train=12, n_eval=4, seed=1, snapshots=False, world="floating")
    doc = json.loads((out / "results.json").read_text())
    assert doc["acquisition"] == "active" and doc["train"]["trials"] == 12
    assert [p["episodes"] for p in doc["learning_curve"]] == [6, 12]
    assert doc["learning_curve"][-1]["successes"] == doc["guided"]["successes"]
    assert all(p["trials"] == 4 for p in doc["learning_curve"])
    assert (out / "learning_curve.png").stat().st_size > 1000
    # the same training scenes as the random protocol, the same first (bootstrap) parameters
    assert [e.experience["context"] for e in r.train] == [e.experience["context"] for e in rnd.train]
    assert [e.experience["parameters"] for e in r.train[:4]] == [e.experience["parameters"] for e in rnd.train[:4]]
    assert rnd.to_json()["acquisition"] == "random" and rnd.learning_curve == []


def test_the_cli_rejects_a_bad_acquisition(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["experiment", "drawer_handle", "--acquisition", "greedy"])
    assert exc.value.code == 2
    assert "--acquisition" in capsys.readouterr().err
    assert main(["experiment", "drawer_handle", "--curve-eval", "0"]) == 2
    assert "--curve-eval" in capsys.readouterr().err


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
def test_collect_with_the_active_sampler_is_the_active_training_loop(tmp_path):
    """``execplain collect --sampler active`` runs Algorithm 1's episodes chosen one by one."""
    assert "active" in SAMPLER_NAMES
    got = collect("drawer_handle", 8, sampler="active", seed=2, world="floating").experiences
    assert got == [e.experience for e in run_active_training("drawer_handle", 2, 8, world="floating")]
    out = tmp_path / "active.jsonl"
    argv = ["collect", "drawer_handle", "--world", "floating", "--episodes", "8", "--sampler", "active", "--seed", "2"]
    assert main([*argv, "--out", str(out)]) == 0
    assert [json.loads(line) for line in out.read_text().splitlines()] == got
