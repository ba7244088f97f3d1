"""The dashboard in a real browser: every page loads clean, and the flows end with the right
content (explain rejected -> apply fix -> accepted; sample rejections with reasons; a simulated
episode's snapshot and outcome; an experiment job to done)."""

from __future__ import annotations

from typing import Any

import pytest

from execplain.sim.scenarios import SCENARIOS

from .conftest import open_page, serve
from .helpers import fill_parameters, form_context, model_id, open_try, pick_world, show_all_rejected

pytestmark = pytest.mark.slow  # a browser on a real server: the full lane runs these (docs/contributing.md)

BAD_GRASP = {"dx": -0.12, "dy": 0.0, "dz": 0.08}  # 8 cm above the box centre: above, not centred along z


def verdict(page: Any) -> str:
    return str(page.locator("[data-testid=explain-result] [data-testid=verdict]").text_content())


def test_every_page_loads_clean(browser, server, api):
    drawer, cup = model_id(api, "drawer_handle"), model_id(api, "cup")
    total = api.get("/v1/models").json()["total"]
    with open_page(browser, server) as (page, rec):
        page.goto("/")  # redirects to /ui
        assert page.url.endswith("/ui") or "/ui#" in page.url
        page.wait_for_selector("[data-testid=model-row]")
        assert page.locator("[data-testid=model-list] [data-testid=model-row]").count() == total
        for mid in (drawer, cup):
            page.goto(f"/ui#/models/{mid}")
            page.wait_for_selector("[data-testid=preconditions] tbody tr")
            page.wait_for_function("() => document.querySelector('[data-testid=success-map]').naturalWidth > 0")
            page.wait_for_function("() => document.querySelector('[data-testid=training-points]').naturalWidth > 0")
            model = api.get(f"/v1/models/{mid}").json()
            rows = sum(len(m["preconditions"]) for m in model["modes"].values())
            assert page.locator("[data-testid=preconditions] tbody tr").count() == rows
            assert "pre(" in page.locator("[data-testid=asp-program]").text_content()
            assert "(define (domain" in page.locator("[data-testid=pddl-export]").text_content()
            open_try(page, mid)
            page.goto(f"/ui#/models/{mid}/simulate")
            page.wait_for_selector("[data-testid=sim-run]")
    assert any("/plots/success_map.png" in u for u in rec.requests)


def test_explain_rejects_names_every_violation_and_the_fix_makes_it_accepted(page, api):
    mid = model_id(api, "drawer_handle")
    open_try(page, mid)
    spec = api.get("/v1/actions/grasp_handle").json()
    for name in spec["parameters"]:  # one input per action parameter, named by it
        assert page.locator(f"[data-testid=explain-form] input[name={name}]").count() == 1
    assert form_context(page), "the form is prefilled from a training experience"
    fill_parameters(page, BAD_GRASP)
    page.click("[data-testid=explain-submit]")
    page.wait_for_selector("[data-testid=explain-result] [data-testid=verdict]")
    expected = api.post(f"/v1/models/{mid}/explain", json={"context": form_context(page), "parameters": BAD_GRASP}).json()
    assert not expected["accepted"] and expected["violated"]
    result = page.locator("[data-testid=explain-result]")
    assert verdict(page) == "rejected"
    text = result.text_content()
    for v in expected["violated"]:
        assert v["relation"] in page.locator("[data-testid=violated]").text_content()
    for lit in expected["literals"]:  # every literal with its quantity
        assert lit["quantity"]["name"] in text
    page.click("[data-testid=apply-fix]")
    page.wait_for_function("() => document.querySelector('[data-testid=explain-result] [data-testid=verdict]').textContent === 'accepted'")
    fix = expected["counterfactual"]["parameters"]
    for name, value in fix.items():
        assert float(page.input_value(f"input[name={name}]")) == pytest.approx(value, abs=1e-5)
    assert page.locator("[data-testid=apply-fix]").count() == 0


def test_sample_lists_rejected_candidates_with_their_reasons(page, api):
    mid = model_id(api, "drawer_handle")
    open_try(page, mid)
    context = form_context(page)
    for seed in range(100):  # a seed whose draw has rejections (the same request the page sends)
        expected = api.post(
            f"/v1/models/{mid}/sample", json={"context": context, "count": 8, "seed": seed, "include_rejected": True}
        ).json()
        if expected["rejected"]:
            break
    assert expected["rejected"], "no seed gave a rejection"
    page.fill("input[name=count]", "8")
    page.fill("input[name=seed]", str(seed))
    page.click("[data-testid=sample-submit]")
    page.wait_for_selector("[data-testid=sample-result] table")
    rows = page.locator("[data-testid=sample-rejected]")
    assert rows.count() == min(20, len(expected["rejected"]))  # the first 20, the rest on request
    show_all_rejected(page)
    assert rows.count() == len(expected["rejected"])
    assert page.locator("[data-testid=sample-accepted]").count() == len(expected["samples"])
    for i, rejected in enumerate(expected["rejected"]):
        for reason in rejected["reasons"]:
            assert reason in rows.nth(i).text_content()
    rows.nth(0).locator("[data-testid=why]").click()
    page.wait_for_selector("[data-testid=sample-rejected] .why > *")
    why = api.get(f"/v1/samples/{page.locator('[data-testid=sample-rejected] td').first.text_content().lstrip('#')}/why").json()
    assert why["status"] == "rejected"
    assert ("fix:" in rows.nth(0).text_content()) == (why["explanation"]["counterfactual"] is not None)
    for lit in why["explanation"]["literals"]:  # the violated literals in words
        assert (lit["text"] in rows.nth(0).text_content()) == (not lit["holds"])


@pytest.mark.parametrize("method", ["r_minus", "r_plus", "guided"])
def test_every_sampling_method_can_be_chosen(page, api, method):
    """The form sends the chosen method, and the page shows the server's answer for exactly that
    request."""
    mid = model_id(api, "drawer_handle")
    open_try(page, mid)
    context = form_context(page)
    page.select_option("select[name=method]", method)
    page.fill("input[name=count]", "3")
    page.fill("input[name=seed]", "2")
    page.click("[data-testid=sample-submit]")
    page.wait_for_selector("[data-testid=sample-result] table")
    assert page.locator("[data-testid=sample-result] .error").count() == 0
    expected = api.post(
        f"/v1/models/{mid}/sample", json={"context": context, "count": 3, "seed": 2, "method": method, "include_rejected": True}
    ).json()
    assert page.locator("[data-testid=sample-accepted]").count() == len(expected["samples"]) == 3
    text = page.locator("[data-testid=sample-result]").text_content()
    for s in expected["samples"]:  # the page shows the same draws
        assert f"dx = {s['parameters']['dx'] * 100:+.1f} cm".replace("+", "") in text


def test_diagnose_takes_an_outcome(page, api):
    mid = model_id(api, "drawer_handle")
    open_try(page, mid)
    fill_parameters(page, {"dx": 0.0, "dy": 0.0, "dz": 0.0})
    page.select_option("select[name=outcome]", "severe")
    page.click("[data-testid=diagnose-submit]")
    page.wait_for_selector("[data-testid=diagnose-result] pre")
    text = page.locator("[data-testid=diagnose-result]").text_content()
    assert "Outcome: severe" in text and "violation" in text


def test_a_simulated_episode_shows_its_snapshot_and_the_teachers_outcome(page, api):
    mid = model_id(api, "drawer_handle")
    page.goto(f"/ui#/models/{mid}/simulate")
    pick_world(page)
    page.check("input[name=record]")
    page.click("[data-testid=sim-run]")
    page.wait_for_function("() => document.querySelector('[data-testid=sim-snapshot]').naturalWidth > 0", timeout=90_000)
    outcome = page.locator("[data-testid=sim-outcome]").text_content()
    assert "Teacher's outcome" in outcome and ("success" in outcome or "failure" in outcome)
    experience_id = int(outcome.split("recorded as experience #")[1].split()[0])
    stored = api.get("/v1/experiences", params={"limit": 1, "offset": experience_id - 1}).json()["experiences"][0]
    assert stored["id"] == experience_id and stored["model_id"] == mid
    words = "success" if stored["success"] else ("severe failure" if stored["severity"] == "severe" else "failure")
    assert page.locator("[data-testid=sim-outcome] .verdict").text_content() == words


@pytest.mark.slow
def test_an_experiment_job_shows_progress_then_its_table(page, api):
    mid = model_id(api, "cup")
    page.goto(f"/ui#/models/{mid}/simulate")
    page.fill("input[name=n_train]", "24")
    page.fill("input[name=n_eval]", "2")
    page.locator("[data-testid=experiment-start]").locator("xpath=..").locator("input[name=seed]").fill("5")
    pick_world(page.locator("section.card", has=page.locator("[data-testid=experiment-start]")))
    page.click("[data-testid=experiment-start]")
    page.wait_for_selector("[data-testid=experiment-status][data-status]", timeout=120_000)
    assert page.get_attribute("[data-testid=experiment-status]", "data-status") == "done"
    assert page.eval_on_selector("[data-testid=experiment-progress]", "e => e.value") == 1
    table = page.locator("[data-testid=experiment-table]").text_content()
    assert "R+ opt" in table and "Before learning" in table and "/ 2" in table


def test_the_api_key_is_asked_for_and_kept_in_session_storage_only(browser, tmp_path):
    with serve(tmp_path, EXECPLAIN_API_KEY="s3cret-key") as url, open_page(browser, url) as (page, _):
        page.goto("/ui")
        page.wait_for_selector("[data-testid=api-key-dialog][open]")
        page.fill("[data-testid=api-key-input]", "s3cret-key")
        page.click("[data-testid=api-key-submit]")
        page.wait_for_selector("[data-testid=model-row]")
        assert page.evaluate("sessionStorage.getItem('execplain.apiKey')") == "s3cret-key"
        assert page.evaluate("localStorage.length") == 0 and page.context.cookies() == []
        page.goto(f"{url}/ui#/models/1/try")
        page.wait_for_selector("[data-testid=explain-form] [data-parameter]")
        page.click("[data-testid=sample-submit]")  # a write: needs the key
        page.wait_for_selector("[data-testid=sample-result] table")


def test_the_simulate_page_offers_the_registrys_scenarios_of_the_models_action(page, api):
    page.goto(f"/ui#/models/{model_id(api, 'cup')}/simulate")
    page.wait_for_selector("[data-testid=sim-run]")
    offered = page.locator("select[name=scenario]").first.locator("option").all_text_contents()
    assert offered == ["pull_cup"] + [n for n, s in SCENARIOS.items() if s.action == "pull" and n != "pull_cup"]
