"""Every error answers JSON ``{"detail": {"field", "message", "code", ...}}``; no bad input gives a 500.

Core errors map by class: invalid input (spec, experiences, context, parameters, model document,
unknown action) -> 422; learning impossible, context in an unlearned mode, sampling failed -> 409.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from starlette.exceptions import HTTPException as StarletteHTTPException

from execplain.rules.errors import ExecplainError, LearningError, ModeNotLearnedError, SamplingError

from ..limits import LimitReached
from ..schemas.common import CORE_ERROR
from .middleware import body_parse_error
from .responses import OrjsonResponse as JSONResponse

__all__ = ["install_error_handlers", "error_body", "field_of", "NotFound", "Conflict"]

log = logging.getLogger("execplain.api")

_CODES = {
    400: "bad_request",
    401: "unauthorized",
    403: "forbidden",
    404: "not_found",
    405: "method_not_allowed",
    408: "timeout",
    409: "conflict",
    413: "too_large",
    415: "unsupported_media_type",
    422: "invalid",
    429: "too_many",
    500: "internal",
}
_UNION_TAGS = frozenset({"int", "float", "str", "bool", "none", "list", "dict"})
_BODY_UNPARSED = "There was an error parsing the body"  # FastAPI's words, raised from the parser's exception


class NotFound(ExecplainError):
    """An unknown id (404)."""


class Conflict(ExecplainError):
    """The request conflicts with stored state (409)."""


def error_body(message: str, field: str | None = None, code: str = "invalid", **extra: Any) -> dict[str, Any]:
    detail: dict[str, Any] = {"field": field, "message": message, "code": code}
    detail.update({k: v for k, v in extra.items() if v is not None})
    return {"detail": detail}


def field_of(loc: tuple[Any, ...] | list[Any]) -> str:
    """A pydantic location as a JSON path: ('body', 'experiences', 3, 'context') -> experiences[3].context."""
    parts = list(loc)
    if parts and parts[0] in ("body", "query", "path", "header"):
        parts = parts[1:]
    # a union's member is named in the location ('time', 'float'; 'function-after[_name(), str]'):
    # the member is no field of the JSON document
    parts = [p for p in parts if isinstance(p, int) or (p not in _UNION_TAGS and "[" not in str(p))]
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + str(p)
    return out or "body"


def _field(error: Mapping[str, Any]) -> str:
    """The JSON path a validation error names; a core check's error (schemas.common.core_checked)
    names its own field under the checked value's parent."""
    loc = tuple(error.get("loc", ()))
    ctx = error.get("ctx") or {}
    if error.get("type") == CORE_ERROR and ctx.get("field"):
        parent = field_of(loc[:-1])
        return ctx["field"] if parent == "body" else f"{parent}.{ctx['field']}"
    return field_of(loc)


def _status_of(exc: ExecplainError) -> tuple[int, str]:
    if isinstance(exc, LimitReached):
        return exc.status, exc.code
    if isinstance(exc, NotFound):
        return 404, "not_found"
    if isinstance(exc, SamplingError):
        return 409, "sampling_failed"
    if isinstance(exc, ModeNotLearnedError):
        return 409, "mode_not_learned"
    if isinstance(exc, (LearningError, Conflict)):
        return 409, "conflict"
    return 422, "invalid"


def install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(ExecplainError)
    async def execplain_error(_: Request, exc: ExecplainError) -> JSONResponse:
        status, code = _status_of(exc)
        extra: dict[str, Any] = {}
        if isinstance(exc, SamplingError):
            extra = {"by_literal": exc.by_literal, "candidates": exc.candidates}
        headers = None
        if isinstance(exc, LimitReached) and exc.retry_after_s is not None:
            headers = {"Retry-After": str(exc.retry_after_s)}
        return JSONResponse(error_body(exc.message, exc.field, code, **extra), status_code=status, headers=headers)

    @app.exception_handler(RequestValidationError)
    async def validation_error(_: Request, exc: RequestValidationError) -> JSONResponse:
        errors = [
            {
                "field": "body" if e.get("type") == "json_invalid" else _field(e),
                "message": (
                    f"malformed JSON at character {e['loc'][-1]}: {e.get('ctx', {}).get('error', e.get('msg'))}"
                    if e.get("type") == "json_invalid"
                    else str(e.get("msg", "invalid"))
                ),
                "type": str(e.get("type", "")),
            }
            for e in exc.errors()
        ]
        first = errors[0] if errors else {"field": "body", "message": "invalid request"}
        return JSONResponse(
            error_body(first["message"], first["field"], "invalid", errors=errors if len(errors) > 1 else None), status_code=422
        )

    @app.exception_handler(StarletteHTTPException)
    async def http_error(_: Request, exc: StarletteHTTPException) -> JSONResponse:
        detail = exc.detail
        if exc.status_code == 400 and detail == _BODY_UNPARSED:
            # FastAPI's answer to a body json.loads gave up on: what went wrong (nesting too deep), naming the body
            if isinstance(exc.__cause__, (RecursionError, UnicodeDecodeError)):
                return JSONResponse(error_body(body_parse_error(exc.__cause__), "body", "invalid"), status_code=422)
            return JSONResponse(error_body(str(detail), "body", "bad_request"), status_code=400)
        if isinstance(detail, dict) and "message" in detail:
            body = {"detail": {"field": None, "code": _CODES.get(exc.status_code, "error"), **detail}}
        else:
            body = error_body(str(detail), None, _CODES.get(exc.status_code, "error"))
        return JSONResponse(body, status_code=exc.status_code, headers=getattr(exc, "headers", None))

    @app.exception_handler(Exception)
    async def internal_error(request: Request, exc: Exception) -> JSONResponse:
        log.exception("unhandled error on %s %s", request.method, request.url.path)
        return JSONResponse(error_body("internal server error", None, "internal"), status_code=500)
