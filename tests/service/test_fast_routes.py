"""The short path of sample, explain and predict answers exactly as the documented FastAPI route
behind it: the same status and body for well-formed and malformed requests alike (hypothesis),
and the routes stay in the OpenAPI document."""

from __future__ import annotations

import json
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from execplain.service.api.fast_routes import FAST_POSTS, _ShortPath

from .conftest import DRAWER_CONTEXT

FINITE = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
PARAMS = st.fixed_dictionaries({"dx": FINITE, "dy": FINITE, "dz": FINITE})
JUNK = st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.text(max_size=5), st.lists(FINITE, max_size=4), FINITE)


def _body(kind: str, draw: Any) -> Any:
    ctx = draw(st.sampled_from([DRAWER_CONTEXT, {"handle_min": [0.71, -0.21, 0.58]}, {"handle_min": [0.7], "handle_max": [0.9]}]))
    if kind == "explain":
        doc: dict[str, Any] = {"context": ctx, "parameters": draw(PARAMS)}
    elif kind == "predict":
        doc = {"context": ctx, "parameters": draw(st.lists(PARAMS, min_size=1, max_size=3))}
    else:
        doc = {"context": ctx, "count": draw(st.integers(0, 3)), "seed": draw(st.integers(0, 3)), "include_rejected": draw(st.booleans())}
        if draw(st.booleans()):  # guided's ranking options, sometimes with a method they do not apply to
            doc.update(robust_step=draw(st.sampled_from([0, 0.5, 2, -1])), within_data=draw(st.booleans()))
            doc["method"] = draw(st.sampled_from(["guided", "r_plus"]))
    if draw(st.booleans()):  # break it: an extra key, a wrong type, or a missing field
        how = draw(st.sampled_from(["extra", "type", "drop"]))
        key = draw(st.sampled_from(sorted(set(doc) - {"seed"})))  # no seed (or a null one) is a fresh random seed per app
        if how == "extra":
            doc["zz"] = draw(JUNK)
        elif how == "type":
            doc[key] = draw(JUNK)
        else:
            doc.pop(key)
    return doc


@st.composite
def requests(draw: Any) -> tuple[str, bytes, dict[str, str]]:
    kind = draw(st.sampled_from(["sample", "explain", "predict"]))
    model = draw(st.sampled_from(["1", "3", "0", "99", "007", "x"]))
    body = json.dumps(_body(kind, draw)).encode()
    if draw(st.integers(0, 9)) == 0:
        body = draw(st.sampled_from([b"{bad", b"", b"[]", b"null", b"1e999999"]))
    ctype = draw(st.sampled_from(["application/json", "application/json; charset=utf-8", "text/plain", None]))
    return f"/v1/models/{model}/{kind}", body, {} if ctype is None else {"content-type": ctype}


@pytest.fixture(scope="module")
def pair(short_and_plain_apps):
    return short_and_plain_apps


def test_the_short_paths_are_installed_in_front_and_documented(pair):
    fast, plain = pair
    routes = fast.app.router.routes
    short = [i for i, r in enumerate(routes) if isinstance(getattr(r, "endpoint", None), _ShortPath)]
    assert len(short) == len(FAST_POSTS) and short == list(range(len(FAST_POSTS)))
    assert fast.get("/openapi.json").json()["paths"].keys() == plain.get("/openapi.json").json()["paths"].keys()
    assert all(p in fast.get("/openapi.json").json()["paths"] for p in FAST_POSTS)


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(req=requests())
def test_the_short_path_answers_as_fastapi_does(pair, req):
    fast, plain = pair
    path, body, headers = req
    a = fast.post(path, content=body, headers=headers)
    b = plain.post(path, content=body, headers=headers)
    assert a.status_code == b.status_code, (path, body, a.text, b.text)
    assert a.headers.get("content-type") == b.headers.get("content-type")
    assert a.json() == b.json()  # sample ids too: both databases saw the same requests in the same order
