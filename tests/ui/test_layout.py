"""Layout: nothing shows before there is something to show (no empty snapshot box, no placeholder
dash in empty result areas), and a narrow screen gets one column with nothing cut off."""

from __future__ import annotations

from typing import Any

import pytest

from .conftest import open_page
from .helpers import model_id, open_try

pytestmark = pytest.mark.slow  # a browser on a real server: the full lane runs these (docs/contributing.md)

NARROW = 420


def empty_result_areas(page: Any, testids: tuple[str, ...]) -> None:
    for testid in testids:
        box = page.locator(f"[data-testid={testid}]")
        assert box.text_content() == "", testid
        assert box.evaluate("e => getComputedStyle(e, '::before').content") in ("none", "normal"), testid


def test_nothing_shows_before_an_episode_or_a_request(page, api):
    page.goto(f"/ui#/models/{model_id(api, 'cup')}/simulate")
    page.wait_for_selector("[data-testid=sim-run]")
    snapshot = page.locator("[data-testid=sim-snapshot]")
    assert snapshot.get_attribute("hidden") is not None
    assert not snapshot.is_visible() and snapshot.bounding_box() is None
    empty_result_areas(page, ("sim-outcome", "experiment-result"))
    page.goto(f"/ui#/models/{model_id(api, 'drawer_handle')}/try")
    page.wait_for_selector("[data-testid=explain-form] [data-parameter]")
    empty_result_areas(page, ("explain-result", "sample-result", "diagnose-result"))


def overflow(page: Any) -> int:
    """CSS pixels the page is wider than its viewport (what a reader would have to scroll sideways)."""
    return int(page.evaluate("document.documentElement.scrollWidth - window.innerWidth"))


def card(page: Any, title: str) -> dict[str, float]:
    box = page.locator("section.card", has=page.locator("h2", has_text=title)).first.bounding_box()
    assert box is not None, title
    return dict(box)


def test_a_narrow_screen_gets_one_column_and_a_short_header(browser, server, api):
    mid = model_id(api, "drawer_handle")
    with open_page(browser, server, width=NARROW) as (page, _):
        open_try(page, mid)
        page.click("[data-testid=explain-submit]")  # a wide table in the result
        page.wait_for_selector("[data-testid=explain-result] table")
        assert overflow(page) <= 0
        form, explanation = card(page, "Context and parameters"), card(page, "Explanation")
        assert explanation["y"] >= form["y"] + form["height"]  # stacked, not side by side
        assert abs(explanation["x"] - form["x"]) < 1 and form["x"] + form["width"] <= NARROW
        header = page.locator("header.top").bounding_box()
        assert header is not None and header["height"] <= 80  # two lines at most
        for fragment in ("", f"#/models/{mid}", f"#/models/{mid}/simulate"):
            page.goto(f"/ui{fragment}")
            page.wait_for_selector("[data-testid=model-row], [data-testid=preconditions] tbody tr, [data-testid=sim-run]")
            assert overflow(page) <= 0, fragment


def test_a_wide_screen_keeps_two_columns(page, api):
    page.goto(f"/ui#/models/{model_id(api, 'drawer_handle')}/try")
    page.wait_for_selector("[data-testid=explain-form] [data-parameter]")
    form, explanation = card(page, "Context and parameters"), card(page, "Explanation")
    assert explanation["x"] >= form["x"] + form["width"] and abs(explanation["y"] - form["y"]) < 1
    assert overflow(page) <= 0
