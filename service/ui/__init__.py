"""The dashboard: static HTML, CSS and vanilla JavaScript in ``static/``, served by the app at
/ui (service.api.routes.ui). It is a client of the REST API like any other; nothing leaves the
package, so it works on a robot's offline network."""

from __future__ import annotations

from functools import cache
from importlib import resources

__all__ = ["ASSETS", "asset"]

# every file the dashboard loads, with its media type (anything else is 404)
ASSETS: dict[str, str] = {
    "index.html": "text/html; charset=utf-8",
    "style.css": "text/css; charset=utf-8",
    "app.js": "text/javascript; charset=utf-8",
    "api.js": "text/javascript; charset=utf-8",
    "dom.js": "text/javascript; charset=utf-8",
    "models.js": "text/javascript; charset=utf-8",
    "try.js": "text/javascript; charset=utf-8",
    "simulate.js": "text/javascript; charset=utf-8",
    "favicon.svg": "image/svg+xml",
}


@cache
def asset(name: str) -> bytes:
    """The bytes of one shipped asset (read once per process)."""
    return (resources.files(__name__) / "static" / name).read_bytes()
