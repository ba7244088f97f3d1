"""clingo verification: its verdict equals the numpy oracle; the program runs on the clingo CLI."""

from __future__ import annotations

import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from execplain.reasoning.model import learn_model
from execplain.reasoning.sample import sample_parameters
from execplain.rules.asp import state_facts
from execplain.rules.relations import environment, ground, ground_mode
from tests.conftest import drawer_context
from tests.oracle import oracle_accepts, oracle_violations
from tests.synthetic import pull_experiences


def random_states(spec, n_modes):
    radix = [len(r.values) for r in spec.relations]
    return st.lists(st.tuples(st.integers(0, n_modes - 1), st.tuples(*[st.integers(0, r - 1) for r in radix])), min_size=1, max_size=40)


@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_clingo_verdict_equals_numpy_oracle(pull_model, data):
    spec = pull_model.spec
    rows = data.draw(random_states(spec, len(spec.modes)))
    modes = np.asarray([m for m, _ in rows], dtype=np.int8)
    states = np.asarray([s for _, s in rows], dtype=np.int8)
    verdict = pull_model.checker().check(states, modes)
    for m, mode in enumerate(spec.modes):
        sel = modes == m
        expected = oracle_accepts(spec, pull_model.literals(mode), states[sel])
        assert (verdict.accepted[sel] == expected).all()
    for i in range(len(rows)):
        v = verdict.verdict(i)
        assert {r for r, _, _ in v.violated} == oracle_violations(spec, pull_model.literals(spec.modes[modes[i]]), states[i])
        required = {l.relation: l.value for l in pull_model.literals(spec.modes[modes[i]])}
        for rel, expected_value, actual in v.violated:
            j = spec.relation_index(rel)
            assert expected_value == required[rel]
            assert actual == v.observed[rel] != expected_value
            assert actual == spec.relations[j].json_value(int(states[i, j]))  # booleans as bools, ordinals by name


@settings(max_examples=40, deadline=None)
@given(offsets=st.lists(st.tuples(*[st.floats(-0.4, 0.4)] * 3), min_size=1, max_size=30))
def test_grounded_geometric_states_match_oracle_and_axioms(drawer_model, offsets):
    spec = drawer_model.spec
    ctx = {"handle_min": np.array([[0.7, -0.15, 0.69]]), "handle_max": np.array([[0.72, 0.15, 0.71]])}
    states = ground(spec, environment(spec, ctx, np.asarray(offsets)))
    verdict = drawer_model.checker().check(states, np.zeros(len(offsets), np.int8))
    assert (verdict.accepted == oracle_accepts(spec, drawer_model.literals("default"), states)).all()
    assert all(not v.inconsistent and not v.malformed for v in verdict.verdicts)


def test_identical_states_are_solved_once(drawer_model):
    checker = type(drawer_model.checker())(drawer_model.spec, drawer_model.program)
    states = np.zeros((1000, len(drawer_model.spec.relations)), dtype=np.int8)
    states[500:, 4] = 1
    checker.check(states, np.zeros(1000, np.int8))
    assert checker.solves == 2
    checker.check(states, np.zeros(1000, np.int8))
    assert checker.solves == 2


def test_unlearned_mode_is_rejected_by_clingo(pull_spec):
    model = learn_model(pull_spec, [e for e in pull_experiences(80, seed=2) if e["context"]["object_position"][0] < 0.6])
    v = model.checker().check_one(np.zeros(len(pull_spec.relations), np.int8), pull_spec.modes.index("long"))
    assert not v.accepted and v.unlearned


def test_program_is_deterministic(drawer_model, grasp_spec, drawer_experiences):
    again = learn_model(grasp_spec, drawer_experiences, "drawer_handle")
    assert again.program == drawer_model.program


def test_clingo_command_line_accepts_the_program(drawer_model, tmp_path):
    spec = drawer_model.spec
    state = np.zeros(len(spec.relations), dtype=np.int8)
    state[spec.relation_index("above")] = 1
    (tmp_path / "model.lp").write_text(drawer_model.program)
    (tmp_path / "state.lp").write_text(state_facts(spec, 7, state, 0))
    out = subprocess.run(
        [sys.executable, "-m", "clingo", str(tmp_path / "model.lp"), str(tmp_path / "state.lp")], capture_output=True, text=True, timeout=60
    )
    assert "SATISFIABLE" in out.stdout, out.stdout + out.stderr
    assert "violated(7,above,false)" in out.stdout and "accepted(7)" not in out.stdout


@settings(max_examples=40, deadline=None)
@given(rel=st.lists(st.tuples(st.floats(-0.5, 0.5), st.floats(-0.2, 0.2), st.floats(-0.1, 0.1), st.floats(0, 5)), min_size=1, max_size=30))
def test_pull_axioms_hold_for_every_geometric_state(pull_model, rel):
    """The spec's axioms (at most one of in front / behind, at least one of in front / behind /
    level) are facts of the geometry: clingo never finds a grounded state inconsistent."""
    spec = pull_model.spec
    r = np.asarray(rel)
    goal = np.array([0.45, 0.0, 0.78])
    ctx = {
        "object_position": goal[None, :] + r[:, :3],
        "goal_position": np.repeat(goal[None, :], len(r), axis=0),
        "edge_distance": np.full(len(r), 0.5),
    }
    env = environment(spec, ctx, r[:, 3:4])

    verdict = pull_model.checker().check(ground(spec, env), ground_mode(spec, env))
    assert all(not v.inconsistent and not v.malformed for v in verdict.verdicts)


def test_threads_get_their_own_clingo_control_and_agree(drawer_model):
    """Concurrent sampling from 8 threads gives exactly the sequential results (one Control per thread)."""

    def run(seed):
        res = sample_parameters(drawer_model, drawer_context(), count=50, seed=seed, trace=True)
        return res.parameters.tolist(), res.by_literal

    sequential = [run(s) for s in range(16)]
    with ThreadPoolExecutor(8) as pool:
        concurrent = list(pool.map(run, range(16)))
    assert concurrent == sequential
