"""The REST side of the input checks: a swapped context box and an outcome that is no failure
are 422 naming the field, as the core's InputError (tests/core/test_input_checks.py)."""

from __future__ import annotations

from typing import Any

import pytest

from .conftest import DRAWER_CONTEXT, GOOD_GRASP

SWAPPED = {"handle_min": [0.89, 0.18, 0.69], "handle_max": [0.71, -0.21, 0.58]}
SWAPPED_MESSAGE = "0.71 is below handle_min[0] = 0.89"


def detail(response: Any, status: int = 422) -> dict[str, Any]:
    assert response.status_code == status, response.text
    return response.json()["detail"]


@pytest.mark.parametrize(
    "route, extra",
    [
        ("sample", {}),
        ("explain", {"parameters": GOOD_GRASP}),
        ("diagnose", {"parameters": GOOD_GRASP}),
        ("predict", {"parameters": [GOOD_GRASP]}),
    ],
)
def test_a_swapped_box_is_422_naming_the_corner(shared_client, route, extra):
    d = detail(shared_client.post(f"/v1/models/1/{route}", json={"context": SWAPPED, **extra}))
    assert d == {"field": "context.handle_max[0]", "message": SWAPPED_MESSAGE, "code": "invalid"}


def test_posting_an_experience_with_a_swapped_box_is_422_naming_it(shared_client, drawer_records):
    records = [dict(r) for r in drawer_records[:3]]
    records[1]["context"] = SWAPPED
    before = shared_client.get("/v1/experiences", params={"limit": 1}).json()["total"]
    d = detail(shared_client.post("/v1/experiences", json={"experiences": records}))
    assert d["field"] == "experiences[1].context.handle_max[0]" and d["message"] == SWAPPED_MESSAGE
    assert shared_client.get("/v1/experiences", params={"limit": 1}).json()["total"] == before  # nothing stored


@pytest.mark.parametrize(
    "outcome, field",
    [
        ({"success": True}, "outcome.success"),
        ({"success": True, "severity": "none"}, "outcome.success"),
        ({"severity": "bad"}, "outcome.severity"),
        ({"succes": False}, "outcome.succes"),
    ],
)
def test_an_outcome_that_is_no_failure_is_422(shared_client, outcome, field):
    d = detail(shared_client.post("/v1/models/1/diagnose", json={"context": DRAWER_CONTEXT, "parameters": GOOD_GRASP, "outcome": outcome}))
    assert d["field"] == field


def test_a_failure_with_severity_none_is_diagnosed(shared_client):
    r = shared_client.post(
        "/v1/models/1/diagnose",
        json={"context": DRAWER_CONTEXT, "parameters": GOOD_GRASP, "outcome": {"success": False, "severity": "none"}},
    )
    assert r.status_code == 200 and r.json()["text"].startswith("Outcome: none."), r.text
