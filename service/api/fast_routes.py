"""The hottest routes on a short path. ``GET /health`` is a plain Starlette route calling the same
function in front of the documented FastAPI route (FastAPI's request handling was ~40 us of its
cost: 103 -> 63 us CPU per request on one worker). For sample, explain and predict a plain
Starlette route in front of each documented FastAPI route answers a well-formed request itself (orjson parse, the same pydantic model, the
same endpoint function) and hands anything else to the FastAPI route behind it, which gives its
usual answers (422 naming the field, content types, path ranges). Measured with wrk on one
worker: FastAPI's request handling (parameter solving, body reading and ``json.loads``) costs
~60 us per request, ~10% of an explanation (669 -> 542 us CPU per request, 1,480 -> 1,794 req/s).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, get_type_hints

import orjson
from fastapi import FastAPI
from fastapi.routing import APIRoute
from pydantic import BaseModel, ValidationError
from starlette.requests import Request
from starlette.routing import Route
from starlette.types import Message, Receive, Scope, Send

from ..schemas.common import MAX_ID

__all__ = ["install_fast_routes", "FAST_POSTS"]

# the routes taken (method POST, the FastAPI route's path): sampling, explanations, predictions
FAST_POSTS: tuple[str, ...] = ("/v1/models/{model_id}/sample", "/v1/models/{model_id}/explain", "/v1/models/{model_id}/predict")


def _is_json(content_type: str | None) -> bool:
    if content_type is None:
        return False  # FastAPI (0.12x) refuses a body without a content type: it answers that
    media = content_type.split(";", 1)[0].strip().lower()
    return media == "application/json" or (media.startswith("application/") and media.endswith("+json"))


class _ShortPath:
    """The ASGI app of one short path (an object, so that Starlette's Route calls it as ASGI)."""

    def __init__(self, api_route: APIRoute, model: type[BaseModel], endpoint: Callable[..., Any]) -> None:
        self.api_route, self.model, self.endpoint = api_route, model, endpoint

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        api_route, model, endpoint = self.api_route, self.model, self.endpoint
        request = Request(scope, receive)
        body = await request.body()
        try:
            model_id = _model_id(scope["path_params"]["model_id"])
            if not (1 <= model_id <= MAX_ID and _is_json(request.headers.get("content-type"))):
                raise ValueError
            parsed = model.model_validate(orjson.loads(body))
        except (ValueError, ValidationError, orjson.JSONDecodeError):  # FastAPI answers it as always
            _, child = api_route.matches({**scope, "path_params": {}})
            await api_route.handle({**scope, **child}, _replay(body, receive), send)
            return
        response = await endpoint(model_id=model_id, body=parsed, request=request)
        await response(scope, receive, send)


def _model_id(text: str) -> int:
    """A path's model id: ASCII digits, at most 19 (MAX_ID has 19); ValueError otherwise. Starlette's
    ``int`` convertor would call int() on any run of digits, which raises past 4,300 of them
    outside the handler (a 500), and int() alone takes "1_0", " 1", "01" or non-ASCII digits."""
    if not (0 < len(text) <= 19 and text.isascii() and text.isdigit() and text[0] != "0"):
        raise ValueError(text[:20])
    return int(text)


def _fast(api_route: APIRoute, model: type[BaseModel], endpoint: Callable[..., Any]) -> Route:
    # the id is matched as text and read by _model_id: anything else goes to the FastAPI route
    return Route(api_route.path, _ShortPath(api_route, model, endpoint), methods=["POST"], include_in_schema=False)


def _replay(body: bytes, receive: Receive) -> Receive:
    sent = False

    async def again() -> Message:
        nonlocal sent
        if not sent:
            sent = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()

    return again


def install_fast_routes(app: FastAPI, posts: bool = True) -> None:
    """Put the short paths in front (call after the routes are added): GET /health always (it is
    open to all), the POSTs of FAST_POSTS when ``posts`` (only where no route-level dependency
    guards them: the short path would skip it). The body model is the endpoint's ``body``
    annotation, as FastAPI reads it."""
    fast, health = [], []
    for route in app.router.routes:
        if not isinstance(route, APIRoute):
            continue
        if route.path == "/health" and "GET" in (route.methods or ()):
            # the endpoint only reads the request: Starlette calls it as it is
            health.append(Route("/health", route.endpoint, methods=["GET", "HEAD"], include_in_schema=False))
        elif posts and route.path in FAST_POSTS and "POST" in (route.methods or ()):
            if route.dependencies:
                raise ValueError(f"{route.path} has dependencies the short path would skip")
            fast.append(_fast(route, get_type_hints(route.endpoint)["body"], route.endpoint))
    app.router.routes[0:0] = fast + health
