"""Pure ASGI middleware at the connection's edge: one rule for repeated headers (refused), a
bound on the header count, HEAD answered wherever GET is, and a 500 that keeps the connection
(Starlette re-raises a handler's exception after answering it, and uvicorn then drops the
keep-alive connection, so a client's next request would fail too)."""

from __future__ import annotations

import logging
from typing import Any

import orjson

__all__ = ["HeaderGuard", "HeadAsGet", "KeepConnectionOn500", "SINGLE_HEADERS"]

log = logging.getLogger("execplain.api")
Scope = dict[str, Any]
# headers whose meaning a second copy would change (which key, which body, which retry): sent
# twice they are refused rather than the first or the last silently winning
SINGLE_HEADERS = {
    b"x-api-key": "X-API-Key",
    b"authorization": "Authorization",
    b"idempotency-key": "Idempotency-Key",
    b"content-type": "Content-Type",
    b"content-length": "Content-Length",
    b"content-encoding": "Content-Encoding",
    b"transfer-encoding": "Transfer-Encoding",
    b"host": "Host",
}


async def _send_error(send: Any, status: int, message: str, field: str | None, code: str) -> None:
    data = orjson.dumps({"detail": {"field": field, "message": message, "code": code}})
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(data)).encode())]
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": data})


class HeaderGuard:
    """431 for more than ``max_count`` header fields or a request line and headers over
    ``max_bytes``; 422 naming the header for a second copy of one of SINGLE_HEADERS."""

    def __init__(self, app: Any, max_count: int = 100, max_bytes: int = 16 * 1024) -> None:
        self.app, self.max_count, self.max_bytes = app, max_count, max_bytes

    async def __call__(self, scope: Scope, receive: Any, send: Any) -> None:
        if scope["type"] == "http":
            headers = scope.get("headers") or ()
            if len(headers) > self.max_count:
                await _send_error(
                    send,
                    431,
                    f"{len(headers)} header fields; at most {self.max_count} (EXECPLAIN_MAX_HEADER_COUNT)",
                    "headers",
                    "too_many_headers",
                )
                return
            # the parser stops buffering a head past the limit, but takes one that arrived in a single read whole
            size = len(scope.get("raw_path") or b"") + len(scope.get("query_string") or b"") + sum(len(n) + len(v) + 4 for n, v in headers)
            if size > self.max_bytes:
                message = f"the request line and headers take {size} bytes; at most {self.max_bytes} (EXECPLAIN_MAX_HEADER_BYTES)"
                await _send_error(send, 431, message, "headers", "headers_too_large")
                return
            counts: dict[bytes, int] = {}
            for name, _ in headers:
                if name in SINGLE_HEADERS:
                    counts[name] = counts.get(name, 0) + 1
            twice = next((name for name, n in counts.items() if n > 1), None)
            if twice is not None:
                what = "key" if twice in (b"x-api-key", b"authorization", b"idempotency-key") else "value"
                message = f"given {counts[twice]} times; send one {what} per request"
                await _send_error(send, 422, message, SINGLE_HEADERS[twice], "invalid")
                return
        await self.app(scope, receive, send)


class HeadAsGet:
    """HEAD on any GET route: the GET's status and headers, without its body (RFC 9110, 9.3.2)."""

    def __init__(self, app: Any) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Any, send: Any) -> None:
        if scope["type"] != "http" or scope["method"] != "HEAD":
            await self.app(scope, receive, send)
            return

        async def headers_only(message: dict[str, Any]) -> None:
            if message["type"] == "http.response.body":
                if not message.get("more_body", False):
                    await send({"type": "http.response.body", "body": b""})
                return
            await send(message)

        await self.app({**scope, "method": "GET"}, receive, headers_only)


class KeepConnectionOn500:
    """A handler's exception is logged to ``execplain.api`` and answered 500 here (if nothing was
    sent yet), not re-raised: the server keeps the connection, whatever the worker count."""

    def __init__(self, app: Any) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = False

        async def tracked(message: dict[str, Any]) -> None:
            nonlocal started
            if message["type"] == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, receive, tracked)
        except Exception:  # noqa: BLE001 - any handler's bug: answered, logged, the connection kept
            log.exception("unhandled error on %s %s", scope.get("method"), scope.get("path"))
            if not started:
                await _send_error(send, 500, "internal server error", None, "internal")
