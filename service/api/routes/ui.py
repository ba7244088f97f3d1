"""The dashboard's page and assets (no CDN: everything ships in service/ui/static), plus what
it needs to know before its first API call: whether to ask for the API key."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Path
from fastapi.responses import RedirectResponse, Response

from ...ui import ASSETS, asset
from ..deps import SettingsDep
from ..errors import NotFound

router = APIRouter(include_in_schema=False)

# the page may load only what this server serves (images also as blob: URLs of fetched PNGs)
SECURITY_HEADERS = {
    "Content-Security-Policy": "default-src 'self'; img-src 'self' blob: data:; connect-src 'self'; style-src 'self'; "
    "script-src 'self'; object-src 'none'; base-uri 'none'; frame-ancestors 'none'",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    "Cache-Control": "no-cache",
}


def _asset_response(name: str) -> Response:
    return Response(asset(name), media_type=ASSETS[name], headers=SECURITY_HEADERS)


@router.get("/")
async def root() -> RedirectResponse:
    """The dashboard lives at /ui."""
    return RedirectResponse("/ui", status_code=307)


@router.get("/ui")
async def page() -> Response:
    """The dashboard's single page (views are chosen by the URL fragment)."""
    return _asset_response("index.html")


@router.get("/ui/config.json")
async def config(settings: SettingsDep) -> dict[str, Any]:
    """Which keys the API asks for, so the page can prompt before its first call."""
    write = bool(settings.api_key is not None and settings.api_key.get_secret_value())
    return {"write_key_required": write, "read_key_required": write and settings.read_key_required}


@router.get("/ui/assets/{name}")
async def static_asset(name: Annotated[str, Path(max_length=64)]) -> Response:
    """One shipped file: the scripts, the style sheet, the icon."""
    if name not in ASSETS or name == "index.html":
        raise NotFound(f"no dashboard asset {name!r}", field="name")
    return _asset_response(name)
