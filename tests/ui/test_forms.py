"""Number fields are read in the page before anything is sent: an empty or non-numeric field is
marked and named, and no request goes out (Number("") would have sent a 0 the user never typed)."""

from __future__ import annotations

import json
from typing import Any

import pytest

from .conftest import open_page
from .helpers import model_id, open_try

pytestmark = pytest.mark.slow  # a browser on a real server: the full lane runs these (docs/contributing.md)


def posts(rec: Any, path: str) -> list[str]:
    return [u for u in rec.requests if path in u]


def error_text(page: Any, testid: str) -> str:
    page.wait_for_selector(f"[data-testid={testid}] .error")
    return str(page.locator(f"[data-testid={testid}] .error").text_content())


def invalid(page: Any) -> list[str]:
    return list(page.locator("[aria-invalid=true]").evaluate_all("els => els.map(e => e.getAttribute('aria-label') || e.name)"))


def test_cleared_fields_are_named_marked_and_nothing_is_sent(browser, server, api):
    mid = model_id(api, "drawer_handle")
    with open_page(browser, server) as (page, rec):
        open_try(page, mid)
        kept = page.input_value("[aria-label='handle_max[2]']")
        page.fill("input[name=dz]", "")
        page.fill("[aria-label='handle_max[2]']", "")
        page.click("[data-testid=explain-submit]")
        text = error_text(page, "explain-result")
        assert "dz is empty" in text and "handle_max[2] is empty" in text and "nothing was sent" in text
        assert "0.0" not in text
        assert sorted(invalid(page)) == ["dz", "handle_max[2]"]
        page.click("[data-testid=diagnose-submit]")
        assert "dz is empty" in error_text(page, "diagnose-result")
        page.click("[data-testid=sample-submit]")  # sampling needs the context only
        text = error_text(page, "sample-result")
        assert "handle_max[2] is empty" in text and "dz" not in text
        assert posts(rec, "/explain") == posts(rec, "/diagnose") == posts(rec, "/sample") == []
        page.fill("[aria-label='handle_max[2]']", kept)  # typing clears the field's mark
        assert invalid(page) == ["dz"]
        page.fill("input[name=dz]", "0.02")
        assert invalid(page) == []
        page.click("[data-testid=explain-submit]")
        page.wait_for_selector("[data-testid=explain-result] [data-testid=verdict]")
        assert len(posts(rec, "/explain")) == 1


def test_a_field_that_is_not_a_number_is_refused(browser, server, api):
    mid = model_id(api, "drawer_handle")
    with open_page(browser, server) as (page, rec):
        open_try(page, mid)
        page.fill("input[name=dx]", "")
        page.locator("input[name=dx]").press_sequentially("1e")  # an incomplete exponent: the input's value is ""
        assert page.evaluate("document.querySelector('input[name=dx]').validity.badInput")
        page.click("[data-testid=explain-submit]")
        assert "dx is not a number" in error_text(page, "explain-result")
        assert invalid(page) == ["dx"] and posts(rec, "/explain") == []


def test_an_empty_count_is_refused_and_an_empty_seed_lets_the_server_draw_one(browser, server, api):
    mid = model_id(api, "drawer_handle")
    with open_page(browser, server) as (page, rec):
        open_try(page, mid)
        page.fill("input[name=count]", "")
        page.click("[data-testid=sample-submit]")
        assert "count is empty" in error_text(page, "sample-result") and posts(rec, "/sample") == []
        page.fill("input[name=count]", "2")
        page.fill("input[name=seed]", "")
        with page.expect_response("**/sample") as answer:
            page.click("[data-testid=sample-submit]")
        body = json.loads(answer.value.request.post_data)
        assert "seed" not in body and body["count"] == 2
        page.wait_for_selector("[data-testid=sample-headline]")
        assert f"seed {answer.value.json()['summary']['seed']}." in page.locator("[data-testid=sample-headline]").text_content()


def test_a_model_with_nothing_to_prefill_starts_blank_and_sends_nothing(browser, server, api):
    r = api.post("/v1/models/transfer", json={"action": "grasp_handle", "object": "oven_handle"})
    assert r.status_code == 201, r.text
    mid = r.json()["model"]["id"]
    assert api.get("/v1/experiences", params={"action": "grasp_handle", "object": "oven_handle"}).json()["experiences"] == []
    with open_page(browser, server) as (page, rec):
        open_try(page, mid)
        cells = page.locator(
            "[data-testid=explain-form] input[type=number][data-context], [data-testid=explain-form] input[data-parameter]"
        )
        assert cells.count() > 0 and set(cells.evaluate_all("els => els.map(e => e.value)")) == {""}
        page.click("[data-testid=explain-submit]")
        text = error_text(page, "explain-result")
        spec = api.get("/v1/actions/grasp_handle").json()
        for name in spec["parameters"]:
            assert f"{name} is empty" in text
        assert "handle_min[0] is empty" in text
        assert len(invalid(page)) == cells.count() and posts(rec, "/explain") == []


def test_the_simulate_forms_refuse_empty_fields(browser, server, api):
    mid = model_id(api, "cup")
    with open_page(browser, server) as (page, rec):
        page.goto(f"/ui#/models/{mid}/simulate")
        page.wait_for_selector("[data-testid=sim-run]")
        episode = page.locator("section.card", has=page.locator("[data-testid=sim-run]"))
        episode.locator("input[name=seed]").fill("")
        page.click("[data-testid=sim-run]")
        assert "seed is empty" in error_text(page, "sim-outcome")
        page.fill("input[name=n_eval]", "")
        page.click("[data-testid=experiment-start]")
        assert "evaluation episodes per method is empty" in error_text(page, "experiment-result")
        assert page.locator("[data-testid=experiment-start]").is_enabled()
        assert posts(rec, "/v1/sim/execute") == posts(rec, "/v1/sim/experiments") == []
