"""The grasp teacher: in the panda world "within and around the bounding box of the detected
handle" along every axis (in front of the box, within it, behind its centre, past its back face);
the floating world keeps its own sampler."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from execplain.sim.protocol import training_parameters
from execplain.sim.scenarios import GraspTraining, GraspWithinAndAround
from execplain.sim.scenarios import scenario as get_scenario

boxes = st.tuples(
    st.floats(0.45, 0.85), st.floats(-0.2, 0.2), st.floats(0.3, 1.2), st.floats(0.005, 0.06), st.floats(0.005, 0.2), st.floats(0.005, 0.2)
)


def context(box: tuple[float, ...]) -> dict[str, list[float]]:
    c, half = np.asarray(box[:3]), np.asarray(box[3:])
    return {"handle_min": list(c - half), "handle_max": list(c + half)}


@settings(max_examples=40, deadline=None)
@given(box=boxes, seed=st.integers(0, 2**31))
def test_the_panda_teacher_grasps_in_front_within_behind_and_past_the_box(box: tuple[float, ...], seed: int) -> None:
    ctx = context(box)
    half_x = box[3]
    dx = GraspWithinAndAround().candidates(ctx, np.random.default_rng(seed), 400)[:, 0]
    assert (dx < -half_x).any(), "in front of the box"
    assert ((dx > -half_x) & (dx < 0)).any() and ((dx > 0) & (dx < half_x)).any(), "within it, both sides of its centre"
    assert (dx > half_x).any(), "past its back face"
    assert dx.min() >= -half_x - GraspWithinAndAround().front_reach and dx.max() <= half_x + GraspWithinAndAround().back_reach


@settings(max_examples=20, deadline=None)
@given(box=boxes, seed=st.integers(0, 2**31))
def test_one_draw_is_the_first_of_a_batch_of_the_same_stream(box: tuple[float, ...], seed: int) -> None:
    ctx = context(box)
    one = GraspWithinAndAround().parameters(ctx, np.random.default_rng(seed))
    batch = GraspWithinAndAround().candidates(ctx, np.random.default_rng(seed), 1)[0]
    np.testing.assert_allclose([one["dx"], one["dy"], one["dz"]], batch, atol=1e-5)


def test_each_world_gets_its_own_grasp_teacher_and_shares_the_pull_teacher() -> None:
    drawer, cup = get_scenario("drawer_handle"), get_scenario("pull_cup")
    assert isinstance(drawer.training_in("panda"), GraspWithinAndAround)
    assert isinstance(drawer.training_in("floating"), GraspTraining)
    assert cup.training_in("panda") is cup.training_in("floating") is cup.training


def test_the_floating_teacher_never_grasps_behind_the_estimated_centre() -> None:
    ctx = context((0.7, 0.0, 0.7, 0.03, 0.15, 0.01))
    draws = [training_parameters("drawer_handle", ctx, np.random.default_rng(i), world="floating")["dx"] for i in range(200)]
    assert max(draws) <= 0.0
