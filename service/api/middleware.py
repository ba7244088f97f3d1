"""Pure ASGI middleware: the body guard (size limit, JSON that Python's parser would accept but
JSON does not) and the access log (one structured line per request with its latency)."""
from __future__ import annotations

import json
import logging
import math
import re
import time
from typing import Any

import orjson

__all__ = ["BodyGuard", "AccessLog", "AccessLine", "find_non_finite"]

access_log = logging.getLogger("execplain.access")
# a body none of whose tokens can be non-finite skips the second parse: no NaN/Infinity literal,
# no exponent of three digits or more, no run of 300+ digits (the only ways to overflow a float)
_MAYBE_NON_FINITE = re.compile(rb"NaN|Infinity|[0-9][eE][+-]?[0-9]{3}|[0-9]{300}")
Scope = dict[str, Any]


def find_non_finite(value: Any, path: str = "") -> str | None:
    """The JSON path of the first NaN or infinite number in ``value`` (None if all finite)."""
    stack = [(value, path)]
    while stack:
        v, p = stack.pop()
        if isinstance(v, float):
            if not math.isfinite(v):
                return p or "body"
        elif isinstance(v, dict):
            stack.extend((x, f"{p}.{k}" if p else str(k)) for k, x in reversed(list(v.items())))
        elif isinstance(v, list):
            stack.extend((x, f"{p}[{i}]") for i, x in reversed(list(enumerate(v))))
    return None


async def _send_json(send: Any, status: int, body: dict[str, Any]) -> None:
    data = orjson.dumps(body)
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(data)).encode())]})
    await send({"type": "http.response.body", "body": data})


def _error(message: str, field: str | None, code: str) -> dict[str, Any]:
    return {"detail": {"field": field, "message": message, "code": code}}


class BodyGuard:
    """413 for bodies over ``max_bytes`` (by Content-Length or while streaming); 422 for malformed
    JSON and for NaN/Infinity (literals, or numbers that overflow to infinity), naming the field."""

    def __init__(self, app: Any, max_bytes: int) -> None:
        self.app = app
        self.max_bytes = max_bytes

    async def __call__(self, scope: Scope, receive: Any, send: Any) -> None:
        if scope["type"] != "http" or scope["method"] in ("GET", "HEAD", "OPTIONS", "DELETE"):
            await self.app(scope, receive, send)
            return
        headers = dict(scope.get("headers") or [])
        length = headers.get(b"content-length")
        if length is not None:
            try:
                declared = int(length)
            except ValueError:
                await _send_json(send, 400, _error("invalid Content-Length", "content-length", "bad_request"))
                return
            if declared > self.max_bytes:
                await _send_json(send, 413, _error(f"request body over the limit of {self.max_bytes} bytes", "body", "too_large"))
                return
        chunks, size = [], 0
        while True:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_bytes:
                await _send_json(send, 413, _error(f"request body over the limit of {self.max_bytes} bytes", "body", "too_large"))
                return
            chunks.append(chunk)
            if not message.get("more_body", False):
                break
        body = b"".join(chunks)
        ctype = headers.get(b"content-type", b"").split(b";")[0].strip().lower()
        if body and (not ctype or ctype == b"application/json" or ctype.endswith(b"+json")) and _MAYBE_NON_FINITE.search(body):
            try:
                doc = json.loads(body)
            except (ValueError, RecursionError) as exc:
                await _send_json(send, 422, _error(f"malformed JSON: {exc}", "body", "invalid"))
                return
            where = find_non_finite(doc)
            if where is not None:
                await _send_json(send, 422, _error("must be a finite number (NaN and Infinity are not JSON numbers)", where, "invalid"))
                return

        sent = False

        async def replay() -> dict[str, Any]:
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)


class AccessLine:
    """One access-log line, turned into JSON only when a handler formats it (with ``execplain
    serve``, in the log's listener thread: the event loop only queues the record)."""

    __slots__ = ("method", "path", "status", "ms", "client")

    def __init__(self, method: str, path: str, status: int, ms: float, client: str | None) -> None:
        self.method, self.path, self.status, self.ms, self.client = method, path, status, ms, client

    def __str__(self) -> str:
        return orjson.dumps({"method": self.method, "path": self.path, "status": self.status, "ms": round(self.ms, 2),
                             "client": self.client}).decode()


class AccessLog:
    """``method path status ms`` as one JSON line per request (logger ``execplain.access``); never
    logs headers, so the API key never appears."""

    def __init__(self, app: Any) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        start = time.perf_counter()
        status = 500

        async def send_wrapper(message: dict[str, Any]) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]
            await send(message)

        try:
            await self.app(scope, receive, send_wrapper)
        finally:
            if access_log.isEnabledFor(logging.INFO):
                client = scope.get("client")
                access_log.info("%s", AccessLine(scope["method"], scope["path"], status, (time.perf_counter() - start) * 1000,
                                                 client[0] if client else None))
