"""/docs in a real browser, offline: Swagger UI draws every operation of the OpenAPI 3.1 document
(not only an HTTP 200), fetching nothing but the server's own files."""

from __future__ import annotations

import pytest

from .conftest import open_page

pytestmark = pytest.mark.slow  # a browser on a real server: the full lane runs these (docs/contributing.md)

METHODS = ("get", "put", "post", "delete", "patch", "head", "options")


def test_docs_draws_every_operation_of_the_openapi_31_document(browser, server, api):
    doc = api.get("/openapi.json").json()
    assert doc["openapi"].startswith("3.1")
    operations = sorted((method.upper(), path) for path, item in doc["paths"].items() for method in item if method in METHODS)
    with open_page(browser, server) as (page, _):  # fails on a console error or a request off the server
        page.goto("/docs")
        page.wait_for_selector(".opblock-summary-path", timeout=60_000)
        assert page.locator(".errors-wrapper, .loading-container .errors").count() == 0
        assert "Unable to render" not in page.locator("body").text_content()
        drawn = page.eval_on_selector_all(
            ".opblock",
            "els => els.map(e => [e.querySelector('.opblock-summary-method').textContent.trim(),"
            " e.querySelector('.opblock-summary-path').getAttribute('data-path')])",
        )
        assert sorted(map(tuple, drawn)) == operations
        assert page.locator(".info .title").first.text_content().startswith(doc["info"]["title"])
