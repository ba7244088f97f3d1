"""The samplers as strategy objects: each validates its fields, keeps R (and guided keeps F >= tau),
and the edges' spellings (Python, CLI, REST) name the same strategy and give the same samples."""

from __future__ import annotations

import dataclasses
import glob
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import execplain.reasoning.verify as verify
from execplain.reasoning import Algorithm2, Guided, Sampler, sample_parameters, sampler_for
from execplain.reasoning.compiled import compile_grounding
from execplain.reasoning.model import ExecutionModel
from execplain.reasoning.plan import Plan
from execplain.reasoning.samplers import _REGISTRY, F_BELOW_TAU, METHODS, Proposal
from execplain.rules.errors import InputError, SamplingError
from execplain.rules.experiences import parse_context
from execplain.rules.relations import environment, features, ground
from execplain.rules.spec import spec_from_dict
from execplain.service.cli import main
from tests.conftest import drawer_context, pull_context
from tests.oracle import oracle_accepts

STRATEGIES = [Guided(), Guided(robust_step=0.0, within_data=False), Guided(tau=0.8, group_size=4), Algorithm2(), Algorithm2(verify=False)]


def grounded(model, context, result):
    spec = model.spec
    env = environment(spec, parse_context(spec, context), np.asarray(result.parameters))
    return ground(spec, env), features(spec, env)


@settings(max_examples=20, deadline=None)
@given(
    strategy=st.sampled_from([s for s in STRATEGIES if s.verifying]),
    cy=st.floats(-0.2, 0.2),
    cz=st.floats(0.4, 1.0),
    length=st.floats(0.2, 0.4),
    seed=st.integers(0, 2**31),
)
def test_every_verifying_strategy_samples_satisfy_r_and_guided_keeps_f_above_tau(drawer_model, strategy, cy, cz, length, seed):
    ctx = {"handle_min": [0.69, cy - length / 2, cz - 0.01], "handle_max": [0.71, cy + length / 2, cz + 0.01]}
    result = sample_parameters(drawer_model, ctx, strategy, count=8, seed=seed)
    states, X = grounded(drawer_model, ctx, result)
    assert result.parameters.shape == (8, 3) and result.sampler is strategy
    assert oracle_accepts(drawer_model.spec, drawer_model.literals("default"), states).all()
    if isinstance(strategy, Guided):
        assert (drawer_model.success_model.predict(X)[0] >= strategy.tau).all()


@settings(max_examples=15, deadline=None)
@given(strategy=st.sampled_from([s for s in STRATEGIES if s.verifying]), rx=st.floats(0.0, 0.4), seed=st.integers(0, 2**31))
def test_every_verifying_strategy_keeps_a_pull_s_mode_and_constraints(pull_model, strategy, rx, seed):
    ctx = pull_context(rx, 0.37 + rx)  # the data's table: the goal 8 cm from the edge
    try:
        result = sample_parameters(pull_model, ctx, strategy, count=4, seed=seed)
    except SamplingError as exc:  # F may be below tau for every duration: then it must say so
        assert isinstance(strategy, Guided) and F_BELOW_TAU in exc.by_literal
        return
    states, X = grounded(pull_model, ctx, result)
    assert oracle_accepts(pull_model.spec, pull_model.literals(result.mode), states).all()
    if isinstance(strategy, Guided):
        assert (pull_model.success_model.predict(X)[0] >= strategy.tau).all()


def test_strategies_are_immutable_values_that_name_their_method():
    assert [s.method for s in (Guided(), Algorithm2(), Algorithm2(verify=False))] == list(METHODS)
    assert Guided() == Guided(0.5) and hash(Algorithm2()) == hash(Algorithm2(0.5, True)) and Guided() != Algorithm2()
    with pytest.raises(dataclasses.FrozenInstanceError):
        Guided().tau = 0.7  # type: ignore[misc]
    assert Guided().to_json() == {"method": "guided", "tau": 0.5, "robust_step": 0.5, "within_data": True, "max_severe_risk": 0.25}
    assert Algorithm2(verify=False).to_json() == {
        "method": "r_minus",
        "tau": 0.5,
        "robust_step": None,
        "within_data": None,
        "max_severe_risk": None,
    }


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: Guided(tau=1.5), "tau"),
        (lambda: Guided(tau="x"), "tau"),
        (lambda: Guided(robust_step=-1), "robust_step"),
        (lambda: Guided(robust_step=11), "robust_step"),
        (lambda: Guided(within_data="yes"), "within_data"),
        (lambda: Guided(group_size=0), "group_size"),
        (lambda: Guided(group_size=True), "group_size"),
        (lambda: Algorithm2(tau=-0.1), "tau"),
        (lambda: Algorithm2(verify=1), "verify"),
        (lambda: sampler_for("r_plusplus"), "method"),
        (lambda: sampler_for("r_plus", verify=False), "verify"),
        (lambda: sampler_for("guided", verify=False), "verify"),
        (lambda: sampler_for("r_plus", robust_step=0.0), "robust_step"),
        (lambda: sampler_for("r_minus", within_data=False), "within_data"),
        (lambda: sampler_for("r_plus", group_size=4), "group_size"),
    ],
)
def test_a_bad_strategy_field_is_an_input_error_naming_it(make, field):
    with pytest.raises(InputError) as err:
        make()
    assert err.value.field == field


def test_a_sampler_that_is_not_a_strategy_is_an_input_error(drawer_model):
    with pytest.raises(InputError) as err:
        sample_parameters(drawer_model, drawer_context(), "r_plus")  # type: ignore[arg-type]
    assert err.value.field == "sampler"


def test_sampler_for_maps_every_edge_spelling_to_one_strategy():
    assert sampler_for() == Guided() and sampler_for("guided", tau=0.7) == Guided(tau=0.7)
    assert sampler_for(verify=True) == sampler_for("r_plus") == sampler_for("r_plus", verify=True) == Algorithm2()
    assert sampler_for(verify=False) == sampler_for("r_minus") == Algorithm2(verify=False)
    assert sampler_for(robust_step=0, within_data=False) == Guided(robust_step=0.0, within_data=False)
    assert isinstance(sampler_for(), Sampler)


def test_the_sampler_may_be_given_positionally_or_by_keyword(drawer_model):
    a = sample_parameters(drawer_model, drawer_context(), Guided(tau=0.9), count=5, seed=1)
    b = sample_parameters(drawer_model, drawer_context(), sampler=Guided(tau=0.9), count=5, seed=1)
    assert a.parameters.tolist() == b.parameters.tolist() and a.tau == 0.9


def test_the_model_method_keeps_the_older_keywords_as_a_deprecated_spelling(drawer_model):
    with pytest.warns(DeprecationWarning):
        old = drawer_model.sample(drawer_context(), count=4, seed=2, method="r_plus", tau=0.6)
    new = drawer_model.sample(drawer_context(), Algorithm2(tau=0.6), count=4, seed=2)
    assert [s.parameters for s in old] == [s.parameters for s in new]
    with pytest.raises(InputError):
        drawer_model.sample(drawer_context(), Guided(), method="guided")


CASES = [
    ({"method": "r_plus"}, Algorithm2()),
    ({"method": "r_minus"}, Algorithm2(verify=False)),
    ({"verify": False}, Algorithm2(verify=False)),
    ({}, Guided()),
    ({"method": "guided", "tau": 0.8, "robust_step": 0.0, "within_data": False}, Guided(0.8, 0.0, False)),
]


def _flags(options):
    out = []
    if "method" in options:
        out += ["--method", options["method"]]
    if options.get("verify") is False:
        out += ["--no-verify"]
    if "tau" in options:
        out += ["--tau", str(options["tau"])]
    if "robust_step" in options:
        out += ["--robust-step", str(options["robust_step"])]
    if options.get("within_data") is False:
        out += ["--beyond-data"]
    return out


@pytest.mark.parametrize("options, strategy", CASES)
def test_strategy_objects_equal_the_method_strings_through_the_cli(drawer_model, tmp_path, capsys, options, strategy):
    path = tmp_path / "m.json"
    drawer_model.save(path)
    assert main(["sample", str(path), "--context", json.dumps(drawer_context()), "--count", "4", "--seed", "5", *_flags(options)]) == 0
    got = [json.loads(line)["parameters"] for line in capsys.readouterr().out.splitlines()]
    assert got == [s.parameters for s in sample_parameters(drawer_model, drawer_context(), strategy, count=4, seed=5).samples]


def test_a_bad_strategy_field_on_the_command_line_exits_2_naming_the_flag(drawer_model, tmp_path, capsys):
    path = tmp_path / "m.json"
    drawer_model.save(path)
    for flags, name in (
        (["--robust-step", "-1"], "--robust-step"),
        (["--tau", "2"], "--tau"),
        (["--method", "r_plus", "--beyond-data"], "--beyond-data"),
    ):
        assert main(["sample", str(path), "--context", json.dumps(drawer_context()), *flags]) == 2
        assert name in capsys.readouterr().err


def _plain_copy(model):
    """The same model with the plain path's plan (no compiled grounding): the oracle of the plan."""

    twin = ExecutionModel.from_json(model.to_json())
    twin.__dict__["plan"] = Plan(twin, compiled=False)
    return twin


@settings(max_examples=15, deadline=None)
@given(
    strategy=st.sampled_from(STRATEGIES),
    cy=st.floats(-0.2, 0.2),
    length=st.floats(0.2, 0.4),
    count=st.integers(1, 40),
    seed=st.integers(0, 2**31),
)
def test_the_compiled_plan_gives_exactly_the_samples_of_the_plain_path(drawer_model, strategy, cy, length, count, seed):
    plain = _plain_copy(drawer_model)
    ctx = {"handle_min": [0.69, cy - length / 2, 0.69], "handle_max": [0.71, cy + length / 2, 0.71]}
    a = sample_parameters(drawer_model, ctx, strategy, count=count, seed=seed, trace=True)
    b = sample_parameters(plain, ctx, strategy, count=count, seed=seed, trace=True)
    assert a.parameters.tobytes() == b.parameters.tobytes() and a.by_literal == b.by_literal and a.candidates == b.candidates
    assert [r.to_json() for r in a.rejections] == [r.to_json() for r in b.rejections]


@pytest.mark.parametrize("rx", [0.05, 0.3])
def test_the_compiled_plan_gives_the_plain_path_s_pull_samples(pull_model, rx):
    plain = _plain_copy(pull_model)
    for strategy in STRATEGIES:
        try:
            a = sample_parameters(pull_model, pull_context(rx, 0.37 + rx), strategy, count=6, seed=3)
        except SamplingError:
            with pytest.raises(SamplingError):
                sample_parameters(plain, pull_context(rx, 0.37 + rx), strategy, count=6, seed=3)
            continue
        b = sample_parameters(plain, pull_context(rx, 0.37 + rx), strategy, count=6, seed=3)
        assert a.parameters.tobytes() == b.parameters.tobytes() and a.by_literal == b.by_literal


def test_every_shipped_spec_compiles_to_the_plain_grounding():
    rng = np.random.default_rng(0)
    for path in sorted(glob.glob("rules/specs/*.json")):
        spec = spec_from_dict(json.loads(open(path).read()))
        bind = compile_grounding(spec)
        assert bind is not None, path
        for _ in range(20):
            ctx = {f.name: rng.normal(0.5, 0.3, f.size).tolist() if f.size > 1 else float(rng.normal(0.5, 0.3)) for f in spec.context}
            try:
                parsed = parse_context(spec, ctx)
            except InputError:
                continue
            P = np.column_stack([rng.uniform(p.low - 0.1, p.high + 0.1, 200) for p in spec.parameters])
            with np.errstate(all="ignore"):
                plain = ground(spec, environment(spec, parsed, P))
                assert np.array_equal(bind(parsed)(P), plain), path
                cols = rng.permutation(len(spec.relations))[: rng.integers(1, len(spec.relations) + 1)].tolist()
                assert np.array_equal(compile_grounding(spec, cols)(parsed)(P), plain[:, cols]), (path, cols)


def test_the_plan_is_built_on_first_use_only(drawer_model):
    loaded = ExecutionModel.from_json(drawer_model.to_json())
    loaded.export("asp")
    assert "plan" not in loaded.__dict__
    sample_parameters(loaded, drawer_context())
    assert "plan" in loaded.__dict__


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(1, 64))
def test_a_small_batch_finds_the_distinct_states_as_the_sort_does(drawer_model, seed, n):
    rng = np.random.default_rng(seed)
    spec = drawer_model.spec
    states = rng.integers(0, 2, (n, len(spec.relations))).astype(spec.code_dtype)
    modes = np.zeros(n, dtype=spec.code_dtype)
    checker = drawer_model.checker()
    small = checker.check(states, modes)
    saved, verify.SMALL_BATCH = verify.SMALL_BATCH, 0
    try:
        sorted_ = checker.check(states, modes)
    finally:
        verify.SMALL_BATCH = saved
    assert small.verdicts == sorted_.verdicts and np.array_equal(small.index, sorted_.index)
    assert np.array_equal(small.accepted, sorted_.accepted)


def test_a_fourth_sampler_is_one_new_class(drawer_model):
    @dataclasses.dataclass(frozen=True)
    class Replay(Sampler):
        """Replays F's best training points (no spread), verified by R."""

        tau: float = 0.5
        methods = ("replay",)

        @property
        def method(self):  # type: ignore[override]
            return "replay"

        def proposal(self, plan, centres):
            X_hat = plan.X[centres]
            return Proposal(X_hat, np.zeros_like(X_hat))

    try:
        result = sample_parameters(drawer_model, drawer_context(), sampler_for("replay", tau=0.6), count=3, seed=0)
        X = drawer_model.success_model.X
        assert all(any(np.array_equal(row, x) for x in X) for row in result.parameters) and result.method == "replay"
        with pytest.raises(InputError) as err:
            sampler_for("replay", robust_step=0.0)
        assert err.value.field == "robust_step" and "guided only" in err.value.message
    finally:
        _REGISTRY.pop("replay", None)


@pytest.mark.parametrize("strategy", [Guided(), Algorithm2()])
def test_an_impossible_context_fails_within_max_rounds_steady_batches(drawer_model, strategy):
    ctx = {"handle_min": [0.0, -0.15, 0.69], "handle_max": [2.0, 0.15, 0.71]}  # nothing in front of a 2 m deep box is reachable
    with pytest.raises(SamplingError) as err:
        sample_parameters(drawer_model, ctx, strategy, count=1, seed=0, max_rounds=50)
    assert 0 < err.value.candidates <= 50 * 256  # small batches first, then the steady 256 (F of 50 points)
