"""The dashboard's routes without a browser: the redirect, the packaged assets (nothing from
elsewhere), the key prompt's config, and the PNG plots (rendered once per model version)."""

from __future__ import annotations

import re
from collections import OrderedDict
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from execplain.reasoning.plots import training_points
from execplain.rules.spec import load_action
from execplain.service.api.routes.plots import PngCache
from execplain.service.ui import ASSETS
from tests.service.conftest import make_client, make_settings, seeded_model_id, shared_client  # noqa: F401 (fixture)
from tests.synthetic import grasp_experiences, pull_experiences

STATIC = Path(__file__).resolve().parents[2] / "service" / "ui" / "static"


def test_root_redirects_to_the_dashboard(shared_client):
    r = shared_client.get("/", follow_redirects=False)
    assert r.status_code == 307 and r.headers["location"] == "/ui"
    page = shared_client.get("/ui")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert "default-src 'self'" in page.headers["content-security-policy"]


def test_every_asset_is_in_the_package_and_referenced_locally():
    shipped = {p.name for p in STATIC.iterdir()}
    assert shipped == set(ASSETS)
    for name in shipped:
        text = (STATIC / name).read_text()
        assert not re.search(r"(?:src|href)=\"(?:https?:)?//", text), name  # no absolute or protocol-relative URL
        assert "http://" not in text.replace("http://www.w3.org/2000/svg", "") and "https://" not in text, name
        for ref in re.findall(r"""(?:from|import)\s+["'](\.[^"']+)["']""", text):
            assert Path(ref).name in ASSETS, (name, ref)


def test_assets_are_served_with_their_media_type(shared_client):
    for name, media in ASSETS.items():
        if name == "index.html":
            continue
        r = shared_client.get(f"/ui/assets/{name}")
        assert r.status_code == 200 and r.headers["content-type"] == media and r.content == (STATIC / name).read_bytes()
    r = shared_client.get("/ui/assets/settings.py")
    assert r.status_code == 404 and r.json()["detail"]["field"] == "name"
    assert shared_client.get("/ui/assets/..%2F..%2Fsettings.py").status_code == 404


def test_the_config_says_when_to_ask_for_the_key(shared_client, tmp_path):
    assert shared_client.get("/ui/config.json").json() == {"write_key_required": False, "read_key_required": False}
    with make_client(make_settings(tmp_path, api_key="k", read_key_required=True)) as c:
        assert c.get("/ui/config.json").json() == {"write_key_required": True, "read_key_required": True}
        assert c.get("/ui").status_code == 200  # the page itself is open: it asks for the key
        assert c.get("/v1/models/1/plots/success_map.png").status_code == 401


@pytest.mark.parametrize("picture", ["success_map", "training_points"])
@pytest.mark.parametrize("object_name", ["drawer_handle", "cup"])
def test_plots_are_png_and_rendered_once_per_model_version(shared_client, picture, object_name):
    mid = seeded_model_id(shared_client, object_name)
    first = shared_client.get(f"/v1/models/{mid}/plots/{picture}.png")
    assert first.status_code == 200 and first.headers["content-type"] == "image/png"
    assert first.content.startswith(b"\x89PNG\r\n\x1a\n") and first.headers["server-timing"].startswith("render;dur=")
    cache = shared_client.app.state.png_cache
    assert (mid, picture) in cache._items
    again = shared_client.get(f"/v1/models/{mid}/plots/{picture}.png")
    assert again.content == first.content and again.headers["server-timing"] == "cache;desc=hit"


def test_plots_of_an_unknown_model_are_404(shared_client):
    r = shared_client.get("/v1/models/999/plots/success_map.png")
    assert r.status_code == 404 and r.json()["detail"]["field"] == "model_id"


def test_training_points_are_fig3_offsets_and_fig4_object_goal_and_time():
    grasps = grasp_experiences(12, seed=3)
    pts, labels = training_points(load_action("grasp_handle"), grasps)
    assert labels == ("dx [m]", "dy [m]", "dz [m]") and pts.tolist() == [[e["parameters"][k] for k in ("dx", "dy", "dz")] for e in grasps]
    pulls = pull_experiences(12, seed=4)
    pts, labels = training_points(load_action("pull"), pulls)
    c = [e["context"] for e in pulls]
    assert labels == ("rel_x [m]", "rel_y [m]", "duration [s]")  # read from the spec: two constraint features, the parameter
    assert pts[:, 0].tolist() == [x["object_position"][0] - x["goal_position"][0] for x in c]
    assert pts[:, 2].tolist() == [e["parameters"]["duration"] for e in pulls]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 6), max_size=40), st.integers(1, 4))
def test_the_png_cache_renders_a_key_once_while_it_is_held(keys, size):
    cache, held, renders = PngCache(size), OrderedDict(), []
    for k in keys:
        png = cache.get((k, "p"), lambda k=k: renders.append(k) or f"png{k}".encode())
        assert png == f"png{k}".encode()
        if k in held:  # the oracle: an LRU of `size` keys
            held.move_to_end(k)
        else:
            held[k] = None
            if len(held) > size:
                held.popitem(last=False)
    assert len(renders) == len(keys) - sum(1 for i, k in enumerate(keys) if _was_held(keys[:i], k, size))
    assert list(cache._items) == [(k, "p") for k in held]


def _was_held(history, key, size):
    """Whether an LRU of `size` still holds `key` after the accesses in `history`."""

    lru = OrderedDict()
    for k in history:
        lru.pop(k, None)
        lru[k] = None
        while len(lru) > size:
            lru.popitem(last=False)
    return key in lru
