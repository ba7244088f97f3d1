"""Pure ASGI middleware: the body guard (size limit, JSON only, UTF-8 and no other charset, JSON that Python's parser
would accept but JSON or the store does not) and the access log (one structured line per request
with its latency)."""

from __future__ import annotations

import asyncio
import json
import logging
import math
import re
import time
from typing import Any

import orjson

__all__ = ["BodyGuard", "AccessLog", "AccessLine", "INT_RANGE", "find_unstorable_number", "find_lone_surrogate", "body_parse_error"]

access_log = logging.getLogger("execplain.access")
# a body none of whose tokens can be non-finite, an integer beyond 64 bits or a lone surrogate
# skips the second parse: no NaN/Infinity literal, no exponent of three digits or more (the only
# way a float overflows besides a long integer), no run of 19+ digits (every integer outside
# INT_RANGE has 19 or more), no \u escape of a UTF-16 surrogate (json.loads decodes an unpaired
# one into a str that neither the database driver nor orjson can encode: a 500 where it reached them)
_MAYBE_UNSTORABLE = re.compile(rb"NaN|Infinity|[0-9][eE][+-]?[0-9]{3}|[0-9]{19}|\\u[dD][89a-fA-F]")
# the integers a body may hold: signed 64 bits, what the store's JSON (orjson) writes and reads
# back exactly and every database's integer column holds; a larger one would come back a float
INT_RANGE = (-(2**63), 2**63 - 1)
_SURROGATE = re.compile("[\ud800-\udfff]")
Scope = dict[str, Any]


class _LongInteger:
    """An integer literal too long to be worth converting (Python refuses past 4,300 digits)."""

    __slots__ = ("digits",)

    def __init__(self, text: str) -> None:
        self.digits = len(text.lstrip("-"))


def _parse_int(text: str) -> Any:
    return int(text) if len(text) <= 20 else _LongInteger(text)  # 20 characters hold every integer of INT_RANGE


def find_unstorable_number(value: Any, path: str = "") -> tuple[str, str] | None:
    """(JSON path, message) of the first number in ``value`` that is NaN, infinite, or an integer
    outside INT_RANGE (None if there is none)."""
    stack = [(value, path)]
    while stack:
        v, p = stack.pop()
        if isinstance(v, float):
            if not math.isfinite(v):
                return p or "body", "must be a finite number (NaN and Infinity are not JSON numbers)"
        elif isinstance(v, _LongInteger) or (isinstance(v, int) and not isinstance(v, bool) and not INT_RANGE[0] <= v <= INT_RANGE[1]):
            digits = v.digits if isinstance(v, _LongInteger) else len(str(abs(v))) if v.bit_length() < 14_000 else None
            return p or "body", (
                f"an integer of {digits or 'over 4,000'} digits is outside the signed 64-bit "
                "range [-2**63, 2**63 - 1] that is stored exactly; for a real number, write it with a decimal "
                "point or an exponent (1.5e20)"
            )
        elif isinstance(v, dict):
            stack.extend((x, f"{p}.{k}" if p else str(k)) for k, x in reversed(list(v.items())))
        elif isinstance(v, list):
            stack.extend((x, f"{p}[{i}]") for i, x in reversed(list(enumerate(v))))
    return None


def _printable(text: str) -> str:
    """``text`` with its surrogates spelled as \\udXXX escapes (a field name orjson can write)."""
    return text.encode("utf-8", "backslashreplace").decode("utf-8")


def find_lone_surrogate(value: Any, path: str = "") -> tuple[str, str] | None:
    """(JSON path, message) of the first string, value or key, in ``value`` holding an unpaired
    UTF-16 surrogate (None if there is none); a key's path ends in the key, escaped."""
    stack: list[tuple[Any, str, bool]] = [(value, path, False)]
    while stack:
        v, p, is_key = stack.pop()
        if isinstance(v, str):
            m = _SURROGATE.search(v)
            if m is not None:
                what = "the key" if is_key else "the string"
                return p or "body", (
                    f"not valid Unicode: {what} holds a lone surrogate \\u{ord(m.group()):04x} at character "
                    f"{m.start()} (half of a UTF-16 pair), which cannot be stored"
                )
        elif isinstance(v, dict):
            for k, x in reversed(list(v.items())):
                at = f"{p}.{_printable(k)}" if p else _printable(k)
                stack.append((x, at, False))
                stack.append((k, at, True))  # popped first: a key before its value
        elif isinstance(v, list):
            stack.extend((x, f"{p}[{i}]", False) for i, x in reversed(list(enumerate(v))))
    return None


def body_parse_error(exc: BaseException) -> str:
    """The message for a body Python's JSON parser gave up on (named ``body``)."""
    if isinstance(exc, RecursionError):
        return "JSON nested too deeply (arrays and objects nest at most about 1,000 levels here)"
    if isinstance(exc, UnicodeDecodeError):
        return f"not UTF-8: byte 0x{exc.object[exc.start]:02x} at position {exc.start} ({exc.reason})"
    return f"malformed JSON: {exc}"


def _is_json(ctype: bytes) -> bool:
    return ctype == b"application/json" or (ctype.startswith(b"application/") and ctype.endswith(b"+json"))


async def _send_json(send: Any, status: int, body: dict[str, Any], close: bool = False) -> None:
    data = orjson.dumps(body)
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(data)).encode())]
    if close:  # the rest of the body may still come: the connection cannot carry another request
        headers.append((b"connection", b"close"))
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": data})


def _error(message: str, field: str | None, code: str) -> dict[str, Any]:
    return {"detail": {"field": field, "message": message, "code": code}}


def _charset(params: bytes) -> bytes | None:
    """The charset parameter of a Content-Type's parameters (lower case, unquoted), or None."""
    for param in params.split(b";"):
        key, _, value = param.partition(b"=")
        if key.strip().lower() == b"charset":
            return value.strip().strip(b'"').lower()
    return None


def _refusal(body: bytes, content_type: bytes | None) -> tuple[int, dict[str, Any]] | None:
    """Why a non-empty request body is refused (status, error body), or None: every body of the
    API is a JSON document in UTF-8 that the store can hold."""
    media, _, params = (content_type or b"").partition(b";")
    ctype = media.strip().lower()
    if not _is_json(ctype):
        got = f"got {ctype.decode('latin-1')}" if ctype else "none given"
        return 415, _error(
            f"expected application/json ({got}); send the body as JSON with that Content-Type", "content-type", "unsupported_media_type"
        )
    charset = _charset(params)
    if charset is not None and charset not in (b"utf-8", b"utf8"):
        return 415, _error(
            f"charset {charset.decode('latin-1')} is not supported: send the body as UTF-8 (charset=utf-8, or no charset)",
            "content-type",
            "unsupported_media_type",
        )
    if not body.isascii():
        try:
            body.decode("utf-8")
        except UnicodeDecodeError as exc:
            return 422, _error(body_parse_error(exc), "body", "invalid")
    if _MAYBE_UNSTORABLE.search(body) is None:
        return None
    try:
        doc = json.loads(body, parse_int=_parse_int)
    except (ValueError, RecursionError) as exc:
        return 422, _error(body_parse_error(exc), "body", "invalid")
    bad = find_unstorable_number(doc)
    if bad is not None:
        return 422, _error(bad[1], _printable(bad[0]), "invalid")
    lone = find_lone_surrogate(doc)
    if lone is not None:
        return 422, _error(lone[1], lone[0], "invalid")
    return None


class BodyGuard:
    """413 for bodies over ``max_bytes`` (by Content-Length or while streaming); 415 for a body
    that is not declared JSON or comes compressed; 422 for a body not UTF-8, malformed JSON, and
    NaN/Infinity (literals, or numbers that overflow to infinity), an integer outside INT_RANGE or a
    lone surrogate in a string, naming the field; 408 with ``Connection: close`` for a body that has
    not arrived in full ``timeout_s`` seconds after the request began (uvicorn's timeouts do not
    cover a stalled body: a client that declares 100 bytes and sends 10 would hold a connection and
    a task for ever). Every request body of the API goes through here, short paths included."""

    def __init__(self, app: Any, max_bytes: int, timeout_s: float = 15.0) -> None:
        self.app = app
        self.max_bytes = max_bytes
        self.timeout_s = timeout_s

    async def __call__(self, scope: Scope, receive: Any, send: Any) -> None:
        if scope["type"] != "http" or scope["method"] in ("GET", "HEAD", "OPTIONS", "DELETE"):
            await self.app(scope, receive, send)
            return
        headers = dict(scope.get("headers") or [])
        encoding = headers.get(b"content-encoding", b"identity").strip().lower()
        if encoding not in (b"identity", b""):
            await _send_json(
                send,
                415,
                _error(
                    f"Content-Encoding {encoding.decode('latin-1')} is not supported; send the body uncompressed",
                    "content-encoding",
                    "unsupported_media_type",
                ),
            )
            return
        coding = headers.get(b"transfer-encoding")
        if coding is not None and coding.strip().lower() != b"chunked":
            await _send_json(
                send,
                415,
                _error(
                    f"Transfer-Encoding {coding.decode('latin-1')} is not supported; send the body as is or chunked",
                    "transfer-encoding",
                    "unsupported_media_type",
                ),
                close=True,
            )
            return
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
        chunks: list[bytes] = []
        size = 0
        try:
            async with asyncio.timeout(self.timeout_s):  # one timer for the whole body (a task per chunk would cost more)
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
        except TimeoutError:
            await _send_json(
                send,
                408,
                _error(
                    f"the request body did not arrive within {self.timeout_s:g} s ({size} bytes came; EXECPLAIN_BODY_TIMEOUT_S)",
                    "body",
                    "timeout",
                ),
                close=True,
            )
            return
        body = b"".join(chunks)
        if body:
            refusal = _refusal(body, headers.get(b"content-type"))
            if refusal is not None:
                await _send_json(send, *refusal)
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
        return orjson.dumps(
            {"method": self.method, "path": self.path, "status": self.status, "ms": round(self.ms, 2), "client": self.client}
        ).decode()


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
                access_log.info(
                    "%s",
                    AccessLine(scope["method"], scope["path"], status, (time.perf_counter() - start) * 1000, client[0] if client else None),
                )
