"""The page says at once what its writes and the key prompt did: the header's counts follow each
write, a key is accepted or rejected (with the server's words) when it is entered, and a
transferred model's experiences are named as its source's."""

from __future__ import annotations

import time
from typing import Any

import pytest

from .conftest import open_page, serve
from .helpers import model_id, pick_world

pytestmark = pytest.mark.slow  # a browser on a real server: the full lane runs these (docs/contributing.md)

KEY = "s3cret-key"
REFUSED = "missing or wrong API key (header X-API-Key)"


def header_shows(page: Any, models: int, experiences: int, timeout_ms: float = 10_000) -> None:
    """Wait until the header reads ``models`` models and ``experiences`` experiences."""
    text = f"{models} models · {experiences} experiences"
    page.wait_for_function("t => document.getElementById('health').textContent.startsWith(t)", arg=text, timeout=timeout_ms)


def counts(api: Any, expected: tuple[int, int] | None = None, within_s: float = 3.0) -> tuple[int, int]:
    """/health's (models, experiences); with ``expected``, polled until they match (or ``within_s``
    passes): another worker's writes show within EXECPLAIN_HEALTH_TTL_S (1 s)."""

    deadline = time.monotonic() + within_s
    while True:
        h = api.get("/health").json()
        got = int(h["models"]), int(h["experiences"])
        if expected is None or got == expected or time.monotonic() > deadline:
            return got
        time.sleep(0.1)


def test_the_header_counts_follow_a_recorded_episode_without_a_reload(page, api):
    mid = model_id(api, "drawer_handle")
    before = counts(api)
    page.goto(f"/ui#/models/{mid}/simulate")
    header_shows(page, *before)
    page.evaluate("window.notReloaded = true")
    pick_world(page)
    page.check("input[name=record]")
    page.click("[data-testid=sim-run]")
    page.wait_for_selector("[data-testid=sim-outcome] .verdict", timeout=90_000)
    assert "recorded as experience #" in page.locator("[data-testid=sim-outcome]").text_content()
    after = counts(api, (before[0], before[1] + 1))
    assert after == (before[0], before[1] + 1)
    header_shows(page, *after)
    assert page.evaluate("window.notReloaded === true")  # the same document: no reload


def test_the_header_counts_follow_a_recorded_experiment_job(page, api):
    mid = model_id(api, "cup")
    before = counts(api)
    page.goto(f"/ui#/models/{mid}/simulate")
    header_shows(page, *before)
    page.fill("input[name=n_train]", "12")
    page.fill("input[name=n_eval]", "0")
    experiment = page.locator("section.card", has=page.locator("[data-testid=experiment-start]"))
    experiment.locator("input[name=record]").check()
    pick_world(experiment)
    page.click("[data-testid=experiment-start]")
    page.wait_for_selector("[data-testid=experiment-status][data-status]", timeout=120_000)
    assert page.get_attribute("[data-testid=experiment-status]", "data-status") == "done"
    after = counts(api, (before[0] + 1, before[1] + 12))
    assert after == (before[0] + 1, before[1] + 12)  # the job stored its 12 experiences and one model
    header_shows(page, *after)


def column(page: Any, row: Any, header: str) -> Any:
    """The cell of ``row`` under the model list's column ``header``."""
    headers = page.locator("[data-testid=model-list] thead th").all_text_contents()
    return row.locator("td").nth(headers.index(header))


def test_a_transferred_models_experiences_are_named_as_its_sources(page, api):
    r = api.post("/v1/models/transfer", json={"action": "grasp_handle", "object": "oven_handle"})
    assert r.status_code == 201, r.text
    model, source = r.json()["model"], r.json()["transfer"]["source"]
    assert model["n_experiences"] == len(model["experience_ids"]) > 0
    own = api.get("/v1/models", params={"object": source["object"]}).json()["models"][0]
    page.goto("/ui")
    row = page.locator(f"[data-testid=model-row][data-model-id='{model['id']}']")
    row.wait_for()
    cell = column(page, row, "experiences")
    assert cell.text_content() == f"{model['n_experiences']} (source: {source['object']})"
    assert f"model #{source['model_id']}" in str(cell.locator("[data-testid=transfer-source]").get_attribute("title"))
    assert column(page, row, "successes").text_content().endswith(" (source's)")
    own_row = page.locator(f"[data-testid=model-row][data-model-id='{own['id']}']")  # a model of its own experiences: no note
    assert column(page, own_row, "experiences").text_content() == str(own["n_experiences"])
    assert own_row.locator("[data-testid=transfer-source]").count() == 0
    page.goto(f"/ui#/models/{model['id']}")
    learned = page.locator("[data-testid=learned-from]")
    learned.wait_for()
    assert f"transferred from model #{source['model_id']} ({source['object']})" in learned.text_content()
    assert f"its {model['n_experiences']} experiences, not oven_handle's" in learned.text_content()


def without_refusals(rec: Any, n: int) -> None:
    """Drop Chromium's own console line for each of the ``n`` refused key checks (it logs every
    401), and nothing else."""
    refusal = "console.error: Failed to load resource: the server responded with a status of 401 (Unauthorized)"
    assert rec.errors.count(refusal) == n, rec.errors
    rec.errors[:] = [e for e in rec.errors if e != refusal]


@pytest.fixture(scope="module")
def keyed_server(tmp_path_factory: pytest.TempPathFactory) -> Any:
    with serve(tmp_path_factory.mktemp("keyed"), EXECPLAIN_API_KEY=KEY) as url:
        yield url


def test_a_wrong_key_is_rejected_when_entered_and_the_right_one_accepted(browser, keyed_server):
    with open_page(browser, keyed_server) as (page, rec):
        page.goto("/ui")
        page.wait_for_selector("[data-testid=api-key-dialog][open]")
        page.fill("[data-testid=api-key-input]", "not-the-key")
        page.click("[data-testid=api-key-submit]")
        page.wait_for_function("() => document.querySelector('[data-testid=api-key-error]').textContent.startsWith('Rejected')")
        assert page.locator("[data-testid=api-key-error]").text_content() == f"Rejected: {REFUSED}"
        assert page.locator("[data-testid=api-key-dialog]").get_attribute("open") is not None  # still asking
        assert page.evaluate("sessionStorage.length") == 0  # a rejected key is not kept
        assert sum("/v1/auth/check" in u for u in rec.requests) == 1
        page.fill("[data-testid=api-key-input]", KEY)
        page.press("[data-testid=api-key-input]", "Enter")  # Enter uses the key (not the Cancel button)
        page.wait_for_selector("[data-testid=model-row]")
        assert page.locator("[data-testid=api-key-dialog]").get_attribute("open") is None
        assert page.locator("#key-button").text_content() == "API key ✓"
        assert page.evaluate("sessionStorage.getItem('execplain.apiKey')") == KEY
        without_refusals(rec, 1)


def test_a_kept_key_the_server_no_longer_takes_is_rejected_on_load(browser, keyed_server):
    with open_page(browser, keyed_server) as (page, rec):
        page.goto("/ui")
        page.wait_for_selector("[data-testid=api-key-dialog][open]")
        page.evaluate("sessionStorage.setItem('execplain.apiKey', 'an-old-key')")  # e.g. the server's key was changed
        page.reload()
        page.wait_for_selector("[data-testid=api-key-dialog][open]")
        assert page.locator("#key-message").text_content() == f"The key this tab kept was rejected: {REFUSED}"
        assert page.locator("#key-button").text_content() == "API key…"
        assert page.evaluate("sessionStorage.length") == 0
        page.fill("[data-testid=api-key-input]", KEY)
        page.click("[data-testid=api-key-submit]")
        page.wait_for_selector("[data-testid=model-row]")
        assert page.locator("#key-button").text_content() == "API key ✓"
        without_refusals(rec, 1)
