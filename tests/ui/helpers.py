"""What the browser tests share: a model's id by object, the explain form's context as the API
takes it, filling parameters, an experiment job run through the REST API."""

from __future__ import annotations

import time
from typing import Any

__all__ = ["model_id", "form_context", "fill_parameters", "show_all_rejected", "run_job"]


def model_id(api: Any, object_name: str) -> int:
    return int(api.get("/v1/models", params={"object": object_name}).json()["models"][0]["id"])


def open_try(page: Any, mid: int) -> None:
    """Open model ``mid``'s Try it page and wait until its form has its parameter inputs."""
    page.goto(f"/ui#/models/{mid}/try")
    page.wait_for_selector("[data-testid=explain-form] [data-parameter]")


def form_context(page: Any) -> dict[str, Any]:
    """The context the explain form holds, as the API takes it."""
    cells = page.locator("[data-context]").evaluate_all(
        "els => els.map(e => [e.dataset.context, +e.dataset.index, +e.dataset.size, +e.value])"
    )
    out: dict[str, Any] = {}
    for name, index, size, value in cells:
        if size == 1:
            out[name] = value
        else:
            out.setdefault(name, [0.0] * size)[index] = value
    return out


def fill_parameters(page: Any, parameters: dict[str, float]) -> None:
    for name, value in parameters.items():
        page.fill(f"[data-testid=explain-form] input[name={name}]", str(value))


def show_all_rejected(page: Any) -> None:
    """List every rejected candidate of the sample result (the page lists the first 20)."""
    button = page.locator("[data-testid=show-all-rejected]")
    if button.count():
        button.click()


def pick_world(scope: Any, world: str = "floating") -> None:
    """Choose ``world`` in the Simulate tab's first world menu under ``scope`` (the page: the
    episode card's; a card: its own). The tests not about the world run in the floating one, the
    paper's and the cheapest, so that their figures and their time stay what they were."""
    scope.locator("select[name=world]").first.select_option(world)


def run_job(api: Any, body: dict[str, Any], timeout_s: float = 120.0) -> dict[str, Any]:
    """POST /v1/sim/experiments with ``body`` and poll the job to its end; its result."""
    job_id = api.post("/v1/sim/experiments", json=body).json()["job_id"]
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        job = api.get(f"/v1/jobs/{job_id}").json()
        if job["status"] == "succeeded":
            return dict(job["result"])
        assert job["status"] != "failed", job["error"]
        time.sleep(0.2)
    raise AssertionError(f"job {job_id} did not end in {timeout_s} s")
