"""The Simulate tab's world: the registry's worlds are offered, and an episode in the panda world
shows the arm's snapshot and the teacher's reason."""

from __future__ import annotations

import base64
import zlib
from typing import Any

import numpy as np
import pytest

from execplain.sim.scenarios import DEFAULT_WORLD, WORLD_NAMES

from .helpers import model_id

pytestmark = pytest.mark.slow  # a browser against a real server (docs/contributing.md)


def _snapshot_png(page: Any) -> bytes:
    src = page.get_attribute("[data-testid=sim-snapshot]", "src")
    return base64.b64decode(src.split(",", 1)[1])


def test_the_simulate_tab_offers_the_registrys_worlds_the_models_own_first(page: Any, api: Any) -> None:
    mid = model_id(api, "drawer_handle")
    own = api.get(f"/v1/models/{mid}").json()["metadata"]["world"]
    assert own == "floating" != DEFAULT_WORLD  # the tests' server is seeded with the floating world's models
    page.goto(f"/ui#/models/{mid}/simulate")
    page.wait_for_selector("[data-testid=sim-run]")
    menus = page.locator("select[name=world]")
    assert menus.count() == 2  # the episode's and the experiment's
    for i in range(2):
        offered = menus.nth(i).locator("option").all_text_contents()
        assert offered[0] == own and sorted(offered) == sorted(WORLD_NAMES)
        assert menus.nth(i).input_value() == own  # preselected


def test_an_episode_in_the_panda_world_shows_the_arm(page: Any, api: Any) -> None:
    page.goto(f"/ui#/models/{model_id(api, 'drawer_handle')}/simulate")
    page.wait_for_selector("[data-testid=sim-run]")
    page.locator("select[name=world]").first.select_option("panda")
    page.click("[data-testid=sim-run]")
    page.wait_for_function("() => document.querySelector('[data-testid=sim-snapshot]').naturalWidth > 0", timeout=90_000)
    assert page.locator("[data-testid=sim-reason]").text_content().startswith("panda world: ")
    assert (
        "was learned in the floating world; this episode ran in the panda world" in page.locator("[data-testid=sim-world]").text_content()
    )
    panda = _snapshot_png(page)
    page.locator("select[name=world]").first.select_option("floating")
    page.click("[data-testid=sim-run]")
    page.wait_for_function("() => document.querySelector('[data-testid=sim-reason]')?.textContent.startsWith('floating')", timeout=90_000)
    assert "'s own)" in page.locator("[data-testid=sim-world]").text_content()
    floating = _snapshot_png(page)

    # the Panda's shaded white-and-grey links fill far more of the picture than the floating gripper's
    # small dark palm (the background is pure white, the furniture brown)
    def grey_share(png: bytes) -> float:
        raw = zlib.decompress(b"".join(_chunks(png, b"IDAT")))
        width = int.from_bytes(png[16:20], "big")
        rows = np.frombuffer(raw, dtype=np.uint8).reshape(-1, 1 + 3 * width)[:, 1:].reshape(-1, width, 3)  # filter 0 rows
        rgb = rows.astype(int)
        neutral = (rgb.max(axis=2) - rgb.min(axis=2)) < 16
        return float((neutral & (rgb.min(axis=2) > 60) & (rgb.max(axis=2) < 250)).mean())

    assert grey_share(panda) > grey_share(floating) + 0.03


def _chunks(png: bytes, tag: bytes) -> list[bytes]:
    out, i = [], 8
    while i < len(png):
        n = int.from_bytes(png[i : i + 4], "big")
        if png[i + 4 : i + 8] == tag:
            out.append(png[i + 8 : i + 8 + n])
        i += 12 + n
    return out
