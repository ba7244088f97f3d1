"""The Panda's reflex: the arm stops at the first physics step whose external force passes the
threshold; that is a severe failure naming the link and the force, and nothing later is reported."""

from __future__ import annotations

import pytest

from execplain.sim.panda.episodes import execute_panda
from execplain.sim.teacher import Teacher
from tests.sim.test_panda_episodes import at_true_bar, observed

THRESHOLD = Teacher().severe_force_n


@pytest.mark.parametrize(
    ("scenario", "index", "past"), [("drawer_handle", 3, 0.05), ("drawer_handle", 3, 0.10), ("fridge_handle", 1, 0.10)]
)
def test_a_grasp_driven_into_the_furniture_stops_at_the_threshold_plus_one_step(scenario: str, index: int, past: float) -> None:
    obs = observed(scenario, index)
    ep = execute_panda(obs, at_true_bar(obs, (past, 0.0, 0.0)))
    d = ep.diagnostics
    reflex = d["reflex"]
    assert ep.severity == "severe" and d["reason"].startswith("reflex stop"), d["reason"]
    assert reflex["threshold_n"] == THRESHOLD and reflex["link"] in d["reason"]
    assert reflex["force_before_n"] <= THRESHOLD < reflex["force_n"]  # it stopped at the first step past it
    step = reflex["force_n"] - reflex["force_before_n"]
    assert reflex["force_n"] <= THRESHOLD + step + 1e-9
    assert d["max_contact_force"] == pytest.approx(reflex["force_n"], abs=1e-3)  # nothing after the stop
    assert max(c["peak_force_n"] for c in d["contacts"]) <= reflex["force_n"] + 1e-3
    assert reflex["force_n"] < 100.0  # a compliant arm, not a rigid one (hundreds of newtons)


def test_a_grasp_at_the_bar_never_trips_the_reflex() -> None:
    obs = observed("drawer_handle", 0)
    ep = execute_panda(obs, at_true_bar(obs))
    assert ep.diagnostics["reflex"] is None
