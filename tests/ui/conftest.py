"""Browser tests: Playwright drives Debian's Chromium (``apt-get install chromium``; Playwright's
own browser download is not used) against a real ``execplain serve`` on loopback with a
temporary SQLite file. Every page records its console and its requests: a console error, an
uncaught exception or a request to anything but the server fails the test."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import pytest
from playwright.sync_api import sync_playwright

from tests.serving import running_server

CHROMIUM = os.environ.get("EXECPLAIN_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


@contextmanager
def serve(folder: Path, **env: str) -> Iterator[str]:
    """``execplain serve`` on a free loopback port over ``folder/ui.db``; yields its base URL."""
    with running_server(folder / "ui.db", folder / "server.log", **env) as url:
        yield url


def chromium_or_skip() -> str:
    """The Chromium binary; missing, the test fails in CI (CI=true) and is skipped elsewhere."""
    if os.path.exists(CHROMIUM):
        return CHROMIUM
    message = f"{CHROMIUM} not found: apt-get install -y chromium"
    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        pytest.fail(message + " (CI=true: browser tests may not be skipped)")
    pytest.skip(message)


@pytest.fixture(scope="session")
def browser() -> Iterator[Any]:
    executable = chromium_or_skip()

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS)
        yield b
        b.close()


@dataclass
class Recorder:
    """What a page did: console errors, uncaught exceptions and every request URL."""

    base: str
    errors: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)

    def foreign(self) -> list[str]:
        """Requests that went anywhere but the server under test (data: URLs never leave the page)."""
        ok = (self.base + "/", "data:", "blob:" + self.base + "/")
        return [u for u in self.requests if not u.startswith(ok) and u != self.base]


@contextmanager
def open_page(browser: Any, base: str, width: int = 1400, height: int = 900) -> Iterator[tuple[Any, Recorder]]:
    """A fresh browser context and page (``width`` x ``height`` CSS pixels) on ``base``, checked
    for console errors and foreign requests on exit."""
    context = browser.new_context(viewport={"width": width, "height": height}, base_url=base)
    page = context.new_page()
    page.set_default_timeout(30_000)
    rec = Recorder(base)
    page.on("console", lambda m: rec.errors.append(f"console.{m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: rec.errors.append(f"uncaught: {e}"))
    page.on("request", lambda r: rec.requests.append(r.url))
    try:
        yield page, rec
    finally:
        context.close()
    assert rec.errors == [], rec.errors
    assert rec.foreign() == [], rec.foreign()
    assert rec.requests, "the page made no requests"


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    with serve(tmp_path_factory.mktemp("ui")) as url:
        yield url


@pytest.fixture
def page(browser: Any, server: str) -> Iterator[Any]:
    with open_page(browser, server) as (p, _):
        yield p


@pytest.fixture(scope="module")
def api(server: str) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=server, timeout=60) as c:
        yield c
