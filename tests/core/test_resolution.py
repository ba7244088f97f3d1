"""Discrete choices resolve ties within the decision resolution by index, whatever the last bits."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from execplain.reasoning.ranking import BOUND_KERNEL_TERMS, best_of_groups
from execplain.reasoning.resolution import DECISION_RESOLUTION, decision_keys, first_best, stable_order

GRID = st.integers(-1000, 1000).map(lambda i: i * 1e-3)  # values a grid of constraints or symmetric candidates share


@given(values=arrays(np.float64, st.integers(1, 40), elements=GRID), noise=st.integers(0, 2**32))
def test_last_bit_noise_changes_no_order_and_no_winner(values: np.ndarray, noise: int) -> None:
    jitter = np.random.default_rng(noise).uniform(-1e-12, 1e-12, values.shape) * np.maximum(np.abs(values), 1.0)
    assert stable_order(values + jitter).tolist() == stable_order(values).tolist()
    assert first_best(values + jitter, 1, values.size).tolist() == first_best(values, 1, values.size).tolist()


def test_equal_keys_go_to_the_first_index_and_infinities_stay() -> None:
    scores = np.array([0.5, 0.5 + 1e-15, 0.4, -np.inf, 0.7, 0.7 - 1e-14])
    assert first_best(scores, 2, 3).tolist() == [0, 1]
    assert stable_order(np.array([0.3, 0.1 + 0.2, 0.2])).tolist() == [2, 0, 1]  # 0.1 + 0.2 != 0.3 in float64
    assert decision_keys(np.array([np.inf, -np.inf]))[0] == np.inf and decision_keys(np.array([-np.inf]))[0] == -np.inf


def test_values_a_resolution_apart_stay_ordered() -> None:
    assert stable_order(np.array([0.25 + 2 * DECISION_RESOLUTION, 0.25])).tolist() == [1, 0]


def test_guided_picks_the_first_of_candidates_equal_within_the_score_resolution(drawer_model) -> None:
    """A group of one candidate repeated (scores equal up to float32 rounding): the first wins,
    whether the ranking scores every candidate or only the rivals of the group's leader."""
    sm = drawer_model.success_model
    plan = drawer_model.plan
    x = np.repeat(plan.X[np.argmax(plan.train_mean)][None, :], 8, axis=0) + np.linspace(0, 1e-12, 8)[:, None]
    ok = np.ones(8, dtype=bool)
    steps = drawer_model.plan.robust_steps(0.5, True)
    chosen, _, outranked = best_of_groups(sm, x, ok, 0.1, 1, 8, steps)
    assert np.flatnonzero(chosen).tolist() == [0] and outranked.sum() == 7
    many = np.tile(x, (max(BOUND_KERNEL_TERMS // (8 * sm.X.shape[0]) + 1, 1), 1))  # the pruned contest
    groups = many.shape[0] // 8
    chosen_many, _, _ = best_of_groups(sm, many, np.ones(len(many), dtype=bool), 0.1, groups, 8, steps)
    assert np.flatnonzero(chosen_many).tolist() == [8 * g for g in range(groups)]
