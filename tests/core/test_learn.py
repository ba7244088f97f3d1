"""The entropy learner (eq. 1-3) recovers the paper's precondition sets from generated data."""

from __future__ import annotations

import numpy as np
import pytest

from execplain.reasoning.model import learn_model
from execplain.rules.errors import LearningError
from execplain.rules.learn import learn_preconditions
from tests.synthetic import grasp_experiences, pull_experiences

PAPER_DRAWER = {
    ("centered_z", True),
    ("in_front_of_x", True),
    ("centered_x", False),
    ("in_front_of_y", False),
    ("behind_x", False),
    ("behind_y", False),
    ("above", False),
    ("below", False),
}
PAPER_FRIDGE = (PAPER_DRAWER - {("centered_z", True)}) | {("centered_y", True)}
PAPER_PULL_SHORT = {
    ("centered_y", True),
    ("centered_z", True),
    ("duration", "short"),
    ("in_front_of_x", False),
    ("in_front_of_y", False),
    ("behind_y", False),
    ("above", False),
    ("below", False),
}
PAPER_PULL_LONG = (PAPER_PULL_SHORT - {("duration", "short")}) | {("behind_x", True), ("duration", "long"), ("centered_x", False)}


def literal_set(model, mode):
    return {(l.relation, l.value) for l in model.literals(mode)}


def test_drawer_preconditions_are_the_papers(drawer_model):
    assert literal_set(drawer_model, "default") == PAPER_DRAWER


def test_fridge_preconditions_are_the_papers(fridge_model):
    assert literal_set(fridge_model, "default") == PAPER_FRIDGE


def test_pull_preconditions_are_the_papers_in_both_modes(pull_model):
    assert literal_set(pull_model, "short") == PAPER_PULL_SHORT
    assert literal_set(pull_model, "long") == PAPER_PULL_LONG


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_recovery_is_stable_across_seeds(grasp_spec, pull_spec, seed):
    assert literal_set(learn_model(grasp_spec, grasp_experiences(80, seed=seed)), "default") == PAPER_DRAWER
    pm = learn_model(pull_spec, pull_experiences(120, seed=seed))
    assert literal_set(pm, "short") == PAPER_PULL_SHORT and literal_set(pm, "long") == PAPER_PULL_LONG


def test_literals_carry_probability_entropy_and_support(drawer_model):
    mp = drawer_model.preconditions["default"]
    for lit in mp.preconditions:
        assert lit.entropy < 0.1 and lit.probability > 0.98 and lit.support <= mp.n_successes
    stats = {s.relation: s for s in mp.statistics}
    assert stats["centered_y"].entropy > 0.1  # varies along the bar: not a precondition


def test_entropy_matches_equation_2(grasp_spec):
    # 10 successes, one relation true in 9 of them: H = -(0.9 log2 0.9 + 0.1 log2 0.1)
    k = len(grasp_spec.relations)
    states = np.zeros((10, k), dtype=np.int8)
    states[:9, 0] = 1
    pre = learn_preconditions(grasp_spec, states, np.zeros(10, np.int8), np.ones(10, bool), entropy_threshold=0.5)
    stat = pre["default"].statistics[0]
    assert stat.entropy == pytest.approx(-(0.9 * np.log2(0.9) + 0.1 * np.log2(0.1)))
    assert (grasp_spec.relations[0].name, True) in {(l.relation, l.value) for l in pre["default"].preconditions}
    strict = learn_preconditions(grasp_spec, states, np.zeros(10, np.int8), np.ones(10, bool), entropy_threshold=0.1)
    assert grasp_spec.relations[0].name not in {l.relation for l in strict["default"].preconditions}


def test_only_successes_count(grasp_spec):
    k = len(grasp_spec.relations)
    states = np.zeros((6, k), dtype=np.int8)
    states[3:, 0] = 1  # the failures differ; they must not matter
    pre = learn_preconditions(grasp_spec, states, np.zeros(6, np.int8), np.array([1, 1, 1, 0, 0, 0], bool))
    assert ("in_front_of_x", False) in {(l.relation, l.value) for l in pre["default"].preconditions}


def test_no_experiences_is_an_error(grasp_spec):
    with pytest.raises(LearningError, match="no experiences"):
        learn_model(grasp_spec, [])


def test_all_failures_is_an_error(grasp_spec):
    exps = [e for e in grasp_experiences(40, seed=1) if not e["success"]]
    with pytest.raises(LearningError, match="failures"):
        learn_model(grasp_spec, exps)


def test_a_tried_mode_without_success_is_an_error(pull_spec):
    exps = [e for e in pull_experiences(80, seed=1) if e["success"] or e["context"]["object_position"][0] - 0.45 >= 0.15]
    exps = [e for e in exps if not (e["context"]["object_position"][0] - 0.45 >= 0.15 and e["success"])]
    with pytest.raises(LearningError, match="mode 'long'"):
        learn_model(pull_spec, exps)


def test_an_untried_mode_is_kept_unlearned(pull_spec):
    exps = [e for e in pull_experiences(80, seed=1) if e["context"]["object_position"][0] - 0.45 < 0.15]
    model = learn_model(pull_spec, exps)
    assert model.preconditions["short"].learned and not model.preconditions["long"].learned
