"""Features over parameters and context: the exact Jacobian, F's gradient per parameter by the
chain rule, validation, model documents, and guided sampling through mixed features."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from execplain.reasoning import ExecutionModel, Guided, learn_model, sample_parameters
from execplain.reasoning.features import features_at, invert_features, jacobian_at, parameter_drivers, parameter_gradient
from execplain.reasoning.plots import success_map_png
from execplain.reasoning.success import SuccessModel
from execplain.reasoning.suggest import suggest_parameters
from execplain.reasoning.update import update_model
from execplain.rules.errors import ModelFormatError, SamplingError, SpecError
from execplain.rules.experiences import parse_context
from execplain.rules.spec import load_action, paper_action, spec_from_dict
from tests.golden_pins import SAMPLE_ATOL, check_pin
from tests.synthetic import pull_experiences

DATA = Path(__file__).parent / "data"  # old_pull_cup.json: the shipped pull model before features mixed parameters and context
OFFSET = {"name": "duration_offset", "expr": "duration - max(rx, 0) / 0.1", "unit": "s"}


def mixed_pull_doc() -> dict:
    doc = copy.deepcopy(load_action("pull").to_dict())
    doc["features"][4] = dict(OFFSET)
    return doc


def toy_doc(exprs: list[str]) -> dict:
    """Two parameters a, b and a context vector c (2) with one definition; features from ``exprs``."""
    return {
        "name": "toy",
        "kind": "constrained",
        "context": [{"name": "c", "size": 2}],
        "parameters": [{"name": "a", "low": -2.0, "high": 2.0}, {"name": "b", "low": -2.0, "high": 2.0}],
        "definitions": {"s": "a * c[0] + b"},
        "features": [{"name": "k0", "expr": "c[1]"}] + [{"name": f"f{i}", "expr": e} for i, e in enumerate(exprs)],
        "relations": [{"name": "pos", "expr": "a", "op": ">", "threshold": -9.0}],
    }


# smooth expressions over parameters a, b, the context c and the definition s
_LEAF = st.sampled_from(["a", "b", "c[0]", "c[1]", "s", "0.7", "1.3"])


def _combine(children: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    two = st.tuples(children, children)
    return st.one_of(
        two.map(lambda t: f"({t[0]} + {t[1]})"),
        two.map(lambda t: f"({t[0]} - {t[1]})"),
        two.map(lambda t: f"({t[0]} * {t[1]})"),
        two.map(lambda t: f"({t[0]} / (1 + {t[1]} ** 2))"),
        children.map(lambda e: f"sqrt(1 + {e} ** 2)"),
        two.map(lambda t: f"hypot({t[0]}, 1 + {t[1]} ** 2)"),
        children.map(lambda e: f"-{e}"),
    )


EXPRESSIONS = st.recursive(_LEAF, _combine, max_leaves=6)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # random expressions can overflow; such examples are skipped
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    exprs=st.lists(EXPRESSIONS, min_size=1, max_size=3),
    point=st.tuples(*[st.floats(-1.5, 1.5) for _ in range(4)]),
    seed=st.integers(0, 2**16),
)
def test_f_gradient_per_parameter_through_random_mixed_features_equals_a_finite_difference(exprs, point, seed):
    # + 0.1 b: no feature is a constant; a + b: both parameters drive a feature whatever the random ones read
    doc = toy_doc([f"{e} + 0.1 * b" for e in exprs] + ["a + b"])
    spec = spec_from_dict(doc)
    a, b, c0, c1 = point
    ctx = parse_context(spec, {"c": [c0, c1]})
    rng = np.random.default_rng(seed)
    train_P = rng.uniform(-2, 2, (12, 2))
    X = features_at(spec, ctx, train_P)
    if not np.isfinite(X).all() or np.abs(X).max() > 1e6:
        return
    w = X.shape[1]
    sm = SuccessModel(X, rng.random(12), 0.5, np.full(w, 1.5) + rng.random(w), 0.05, float("nan"))
    P = np.array([[a, b]])
    J = jacobian_at(spec, ctx, P)
    x = features_at(spec, ctx, P)
    if not (np.isfinite(x).all() and np.isfinite(J).all()):  # e.g. sqrt(1 - a ** 2) beyond |a| = 1: no value to differentiate
        return
    grad = parameter_gradient(sm, x, J)[0]
    h = 1e-5
    for j in range(2):
        up, down = P.copy(), P.copy()
        up[0, j] += h
        down[0, j] -= h
        fd = (sm.predict_mean(features_at(spec, ctx, up))[0] - sm.predict_mean(features_at(spec, ctx, down))[0]) / (2 * h)
        assert grad[j] == pytest.approx(fd, rel=1e-4, abs=1e-6)


def test_the_jacobian_is_exact_through_definitions_and_functions():
    spec = spec_from_dict(toy_doc(["s * a", "sqrt(1 + b ** 2)", "max(a, b) / c[0]"]))
    ctx = parse_context(spec, {"c": [2.0, 0.5]})
    J = jacobian_at(spec, ctx, np.array([[0.3, -0.4]]))[0]
    # s = 2a + b: d(s a)/da = 4a + b, d/db = a; sqrt(1 + b^2)' = b / sqrt(1 + b^2); max picks a
    assert J[0].tolist() == [0.0, 0.0]
    assert J[1] == pytest.approx([4 * 0.3 - 0.4, 0.3])
    assert J[2] == pytest.approx([0.0, -0.4 / np.sqrt(1.16)])
    assert J[3] == pytest.approx([0.5, 0.0])


def test_a_parameter_that_drives_no_feature_is_an_error_naming_its_entry():
    doc = mixed_pull_doc()
    doc["features"][4] = {"name": "plain_distance", "expr": "rx"}
    with pytest.raises(SpecError) as err:
        spec_from_dict(doc)
    assert err.value.field == "parameters[0]" and "drives no feature" in err.value.message


def test_a_constant_feature_is_an_error_naming_its_expression():
    doc = mixed_pull_doc()
    doc["features"].append({"name": "one", "expr": "1.5"})
    with pytest.raises(SpecError) as err:
        spec_from_dict(doc)
    assert err.value.field == "features[5].expr"


def test_an_unknown_name_in_a_mixed_feature_is_an_error_naming_it():
    doc = mixed_pull_doc()
    doc["features"][4]["expr"] = "duraton - rx / 0.1"
    with pytest.raises(SpecError) as err:
        spec_from_dict(doc)
    assert err.value.field == "features[4].expr" and "did you mean 'duration'" in err.value.message


def test_a_mixed_feature_knows_its_parameters_and_is_no_constraint():
    spec = spec_from_dict(mixed_pull_doc())
    f = spec.features[4]
    assert f.is_mixed and not f.is_constraint and f.parameters == ("duration",)
    assert spec.mixed and spec.constraint_dims == (0, 1, 2, 3) and spec.free_dims == (4,)


def test_inverting_a_training_point_gives_its_offset_in_another_context():
    spec = spec_from_dict(mixed_pull_doc())
    ctx = parse_context(spec, {"object_position": [0.7, 0, 0.78], "goal_position": [0.45, 0, 0.78], "edge_distance": 0.6})
    target = np.array([[0.0, 0.0, 0.0, 0.0, 0.2]])  # offset 0.2 s
    P = invert_features(spec, ctx, target, np.array([0.0]), np.array([10.0]))
    assert P[0, 0] == pytest.approx(2.5 + 0.2)


@pytest.fixture(scope="module")
def mixed_model() -> ExecutionModel:
    return learn_model(spec_from_dict(mixed_pull_doc()), pull_experiences(120, seed=0), "cup")


def _context(rx: float) -> dict:
    return {"object_position": [0.45 + rx, 0.0, 0.78], "goal_position": [0.45, 0.0, 0.78], "edge_distance": 0.37 + rx}


@pytest.mark.parametrize("rx", [0.05, 0.12, 0.21, 0.33])
def test_guided_samples_through_mixed_features_satisfy_r_and_f_reaches_tau(mixed_model, rx):
    result = sample_parameters(mixed_model, _context(rx), Guided(tau=0.5), count=10, seed=3)
    for s in result.samples:
        assert mixed_model.check(_context(rx), s.parameters).accepted
    mean, _ = mixed_model.predict(_context(rx), [s.parameters for s in result.samples])
    assert (mean >= 0.5).all()
    assert result.success_mean is not None and np.allclose(mean, result.success_mean)


def test_the_model_document_lists_f_features_and_reloads(mixed_model):
    doc = json.loads(json.dumps(mixed_model.to_json()))
    assert doc["success_model"]["features"][4] == OFFSET
    again = ExecutionModel.from_json(doc)
    a = sample_parameters(mixed_model, _context(0.2), count=5, seed=1).parameters
    b = sample_parameters(again, _context(0.2), count=5, seed=1).parameters
    assert a.tobytes() == b.tobytes()
    doc["success_model"]["features"][4]["expr"] = "duration"
    with pytest.raises(ModelFormatError) as err:
        ExecutionModel.from_json(doc)
    assert err.value.field == "success_model.features"


def test_f_drivers_come_per_parameter_by_the_chain_rule(mixed_model):
    spec = mixed_model.spec
    ctx = parse_context(spec, _context(0.25))
    P = np.array([[2.2]])  # 0.3 s short of the nominal 2.5 s: F rises with the duration
    x, J = features_at(spec, ctx, P), jacobian_at(spec, ctx, P)
    (drivers,) = parameter_drivers(mixed_model.success_model, x, J, spec.parameter_names)
    assert drivers and drivers[0][0] == "duration" and drivers[0][1] > 0
    text = mixed_model.explain(_context(0.25), {"duration": 2.2}).success
    assert text is not None and text.drivers[0][0] == "duration"


@pytest.mark.golden
def test_an_old_model_document_without_feature_expressions_loads_and_samples_as_before(remake_golden):
    doc = json.loads((DATA / "old_pull_cup.json").read_text())
    assert "features" not in doc["success_model"]
    model = ExecutionModel.from_json(doc)
    pin = DATA / "old_pull_cup_samples.json"
    old = json.loads(pin.read_text())
    got = sample_parameters(model, old["context"], count=10, seed=0)
    written_by = "pytest --remake-golden" if remake_golden else old["written_by"]
    doc = {"context": old["context"], "samples": [s.parameters for s in got.samples], "written_by": written_by}
    check_pin(pin, doc, remake=remake_golden, atol=SAMPLE_ATOL)


def test_guided_says_what_f_data_lacks_when_it_cannot_sample(mixed_model):
    far = {"object_position": [0.45 + 0.25, 20.0, 0.78], "goal_position": [0.45, 0.0, 0.78], "edge_distance": 0.6}
    with pytest.raises(SamplingError) as err:
        sample_parameters(mixed_model, far, Guided(), count=5, seed=0, max_rounds=2)
    text = str(err.value)
    assert "no success within F's length scale of this context: the nearest success is 20 m away in rel_y (ry)" in text, text


def test_the_shipped_pull_feeds_f_the_duration_offset_and_the_paper_spec_stays_reachable():
    shipped, paper = load_action("pull"), paper_action("pull")
    assert shipped.features[4].name == "duration_offset" and shipped.features[4].is_mixed
    assert paper.features[4].parameter == "duration" and not paper.mixed
    same = ("relations", "axioms", "mode", "definitions", "context", "parameters")
    assert shipped.name == paper.name and all(shipped.to_dict().get(k) == paper.to_dict().get(k) for k in same)
    assert paper_action("grasp_handle") is load_action("grasp_handle")  # no paper variant: the shipped spec


def test_guided_samples_keep_the_mixed_feature_within_f_data(pull_model):
    plan = pull_model.plan
    assert plan.mixed and plan.data_names == ("duration_offset",)
    (lo,), (hi,) = plan.data_range
    spec = pull_model.spec
    for rx in (0.08, 0.2, 0.3):
        res = sample_parameters(pull_model, _context(rx), count=8, seed=0)
        offset = features_at(spec, parse_context(spec, _context(rx)), res.parameters)[:, 4]
        assert ((lo <= offset) & (offset <= hi)).all()


def test_every_verb_runs_through_the_mixed_features(pull_model, pull_experiences_set):
    ctx = _context(0.25)
    e = pull_model.explain(ctx, {"duration": 1.0})  # short in the long mode: R's fix moves the duration
    assert not e.accepted and e.counterfactual is not None and e.counterfactual.verified
    d = pull_model.diagnose(ctx, {"duration": 2.2})
    assert d.correction is None or pull_model.check(ctx, d.correction.parameters).accepted
    s = suggest_parameters(pull_model, ctx, count=2)
    assert all(0.0 <= x.parameters["duration"] <= 10.0 for x in s.suggestions)
    assert success_map_png(pull_model, pull_experiences_set[:40], "pull")[:4] == b"\x89PNG"
    more = update_model(pull_model, pull_experiences(20, seed=99))
    assert more.spec.mixed and sample_parameters(more, ctx, count=3, seed=0).parameters.shape == (3, 1)
    sparse = learn_model(pull_model.spec, pull_experiences_set, "cup", max_exact=100)
    assert type(sparse.success_model).__name__ == "SparseSuccessModel"
    res = sample_parameters(sparse, ctx, count=5, seed=0)
    assert all(sparse.check(ctx, s.parameters).accepted for s in res.samples)
