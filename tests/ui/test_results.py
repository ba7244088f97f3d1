"""The numbers the dashboard shows are the REST answer's for the same request: the experiment
table has every method (guided too) with severe failures and sampling fallbacks; the sample
headline counts R's, the bounds', F's and the ranking's rejections apart; "why?" on a
candidate F rejected shows F's verdict."""

from __future__ import annotations

from collections import Counter
from typing import Any

import pytest

from .helpers import form_context, model_id, open_try, pick_world, run_job, show_all_rejected

pytestmark = pytest.mark.slow  # a browser on a real server: the full lane runs these (docs/contributing.md)

F_BELOW_TAU = "F below tau"
OUTRANKED = "outranked by a candidate F ranks higher"
METHODS = ("before", "r_minus", "r_plus", "guided")


def is_bound(reason: str) -> bool:
    return reason.endswith(
        ("below its lower bound", "above its upper bound", "the range the robot tried")
    )  # bounds, or guided's data range


def is_f(reason: str) -> bool:
    return reason.startswith((F_BELOW_TAU, OUTRANKED))


def open_drawer_try(page: Any, api: Any) -> tuple[int, dict[str, Any]]:
    mid = model_id(api, "drawer_handle")
    open_try(page, mid)
    return mid, form_context(page)


def sample_in_page(page: Any, count: int, seed: int) -> None:
    page.fill("input[name=count]", str(count))
    page.fill("input[name=seed]", str(seed))
    page.click("[data-testid=sample-submit]")
    page.wait_for_selector("[data-testid=sample-result] table")


def first_seed(api: Any, mid: int, context: dict[str, Any], wanted: Any) -> dict[str, Any]:
    """The first seed's REST answer (guided, 8 samples, rejections listed) for which ``wanted`` holds."""
    for seed in range(40):
        out = api.post(f"/v1/models/{mid}/sample", json={"context": context, "count": 8, "seed": seed, "include_rejected": True}).json()
        if wanted(out):
            return dict(out)
    raise AssertionError("no seed in 0..39 gives the rejections this test needs")


@pytest.mark.slow
def test_the_experiment_table_has_every_method_with_severe_failures_and_fallbacks(page, api):
    mid = model_id(api, "cup")
    body = {"scenario": "pull_cup", "world": "floating", "n_train": 8, "n_eval": 3, "seed": 5, "record": False}  # severe failures
    page.goto(f"/ui#/models/{mid}/simulate")
    card = page.locator("section.card", has=page.locator("[data-testid=experiment-start]"))
    card.locator("input[name=n_train]").fill(str(body["n_train"]))
    card.locator("input[name=n_eval]").fill(str(body["n_eval"]))
    card.locator("input[name=seed]").fill(str(body["seed"]))
    pick_world(card, str(body["world"]))
    page.click("[data-testid=experiment-start]")
    page.wait_for_selector("[data-testid=experiment-status][data-status]", timeout=120_000)
    assert page.get_attribute("[data-testid=experiment-status]", "data-status") == "done"
    expected = run_job(api, body)["summary"]
    assert "guided" in card.locator("h2").text_content()
    table = page.locator("[data-testid=experiment-table]")
    methods = [m for m in METHODS if m in expected]
    assert methods == list(METHODS)
    assert table.locator("thead th[data-method]").evaluate_all("els => els.map(e => e.dataset.method)") == methods
    assert "guided" in table.locator("thead").text_content()
    fallbacks = expected["sampling_fallbacks"]
    assert any(expected[m]["severe"] for m in methods)  # the case shows severe failures (fallbacks: as counted)
    for m in methods:

        def cell(row: str) -> str:
            return str(table.locator(f"tr[data-row={row}] td[data-method={m}]").text_content())

        counts = expected[m]
        assert cell("successes") == f"{counts['successes']} / {counts['trials']}"
        assert cell("severe") == str(counts["severe"])
        assert cell("fallbacks") == (f"{fallbacks[m]} / {counts['trials']}" if m in fallbacks else "n/a")


def test_the_sample_headline_counts_r_f_and_the_ranking_apart(page, api):
    mid, context = open_drawer_try(page, api)
    legend = page.locator("[data-testid=explain-form] fieldset legend", has_text="sample").text_content()
    assert "guided" in legend and "R+" in legend and "R-" in legend
    expected = first_seed(
        api,
        mid,
        context,
        lambda o: (
            o["summary"]["by_literal"].get(OUTRANKED)
            and any(not is_f(t) for r in o["rejected"] for t in r["reasons"])
            and any(any(is_bound(t) for t in r["reasons"]) and not all(is_bound(t) for t in r["reasons"]) for r in o["rejected"])
        ),
    )  # a candidate outside F's data range that R rejects too
    s = expected["summary"]
    assert s["method"] == "guided" and len(expected["rejected"]) == s["rejected"]
    sample_in_page(page, 8, s["seed"])
    by_r = sum(1 for r in expected["rejected"] if r["reasons"] and not any(is_f(t) or is_bound(t) for t in r["reasons"]))
    by_bounds = sum(1 for r in expected["rejected"] if any(is_bound(t) for t in r["reasons"]))
    want = {
        "rejected-by-r": by_r,
        "rejected-by-bounds": by_bounds,
        "rejected-by-f": s["by_literal"].get(F_BELOW_TAU, 0),
        "rejected-outranked": s["by_literal"].get(OUTRANKED, 0),
    }
    assert sum(want.values()) == s["rejected"]  # each rejected candidate in one group
    headline = page.locator("[data-testid=sample-headline]")
    text = str(headline.text_content())
    assert f"{s['rejected']} rejected:" in text and f"of {s['candidates']} candidates" in text
    for testid, n in want.items():
        part = headline.locator(f"[data-testid={testid}]")
        if n == 0:
            assert part.count() == 0, testid
        else:
            assert part.get_attribute("data-count") == str(n) and str(part.text_content()).startswith(f"{n} "), testid
    assert f"{by_r} by R (violated literals: " in text

    r_rows = [r for r in expected["rejected"] if r["reasons"] and not any(is_f(t) or is_bound(t) for t in r["reasons"])]
    for key, n in Counter(t for r in r_rows for t in r["reasons"]).items():  # R's literals counted over R's group only
        assert f"{key} ×{n}" in text, key
    for key, n in s["by_literal"].items():  # the bounds and F's data range with by_literal's counts, F's reasons apart
        assert not is_bound(key) or f"{key} ×{n}" in text, key
    assert "rejected by R (by literal: outranked" not in text


def test_why_on_a_candidate_f_rejected_shows_fs_verdict(page, api):
    mid, context = open_drawer_try(page, api)
    expected = first_seed(
        api,
        mid,
        context,
        lambda o: (
            any(r["reasons"][0].startswith(F_BELOW_TAU) for r in o["rejected"])
            and any(r["reasons"][0].startswith(OUTRANKED) for r in o["rejected"])
        ),
    )
    sample_in_page(page, 8, expected["summary"]["seed"])
    show_all_rejected(page)
    rows = page.locator("[data-testid=sample-rejected]")
    assert rows.count() == len(expected["rejected"])
    for reason in (F_BELOW_TAU, OUTRANKED):
        i = next(i for i, r in enumerate(expected["rejected"]) if r["reasons"][0].startswith(reason))
        row = rows.nth(i)
        assert reason in row.text_content()  # the same draw in the same order (stored again: another id)
        row.locator("[data-testid=why]").click()
        row.locator(".why > *").first.wait_for()
        sample_id = str(row.locator("td").first.text_content()).lstrip("#")
        why = api.get(f"/v1/samples/{sample_id}/why").json()["explanation"]
        check = why["success_check"]
        assert row.locator("[data-testid=f-verdict]").count() == 1, reason
        verdict = str(row.locator("[data-testid=f-verdict]").text_content())
        assert f"{check['mean']:.2f} ± {check['std']:.2f} {'≥' if check['meets_tau'] else '<'} tau {check['tau']:g}" in verdict
        assert check["meets_tau"] == (reason == OUTRANKED) and ("below tau" in verdict) == (not check["meets_tau"])
        for d in check["drivers"][:2]:  # what would raise F
            assert f"{'increase' if d['gradient_per_length_scale'] > 0 else 'decrease'} {d['parameter']}" in verdict
        doubts = [line for line in why["text"].split("\n") if line.startswith("But F doubts it")]
        assert bool(doubts) == why["f_doubts"] == (reason == F_BELOW_TAU)
        for line in doubts:
            assert line in row.text_content()
        assert "no fix" not in row.text_content()


def test_why_on_a_candidate_outside_fs_data_names_the_range_not_no_fix(page, api):
    mid, context = open_drawer_try(page, api)
    only_range = lambda r: r["reasons"] and all(t.endswith("the range the robot tried") for t in r["reasons"])  # noqa: E731
    expected = first_seed(api, mid, context, lambda o: any(only_range(r) for r in o["rejected"]))
    sample_in_page(page, 8, expected["summary"]["seed"])
    show_all_rejected(page)
    rows = page.locator("[data-testid=sample-rejected]")
    i = next(i for i, r in enumerate(expected["rejected"]) if only_range(r))
    row = rows.nth(i)
    row.locator("[data-testid=why]").click()
    row.locator("[data-testid=outside-data]").wait_for()
    sample_id = str(row.locator("td").first.text_content()).lstrip("#")
    outside = api.get(f"/v1/samples/{sample_id}/why").json()["explanation"]["outside_data"]
    assert outside and {o["parameter"] for o in outside} == {t.split()[0] for t in expected["rejected"][i]["reasons"]}
    text = str(row.locator("[data-testid=outside-data]").text_content())
    assert all(f"{o['parameter']} = " in text for o in outside) and "guided does not sample there" in text
    assert "no fix" not in str(row.locator(".why").text_content())
