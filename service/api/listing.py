"""Listing pages under a byte budget: rows are encoded one at a time and a page stops before the
row that would take it over ``max_listing_bytes`` (it always holds at least one row), with a
cursor to continue after its last row. ``limit`` still counts rows; the budget bounds what a few
large records cost (each was at most a request body)."""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Annotated, Any, Generic, TypeVar

import orjson
from fastapi import Query
from pydantic import AfterValidator
from pydantic_core import PydanticCustomError
from starlette.responses import Response

from ..schemas.common import MAX_ID, Name

__all__ = ["Page", "paginate", "encode_row", "page_response", "CURSOR_QUERY", "ActionFilter", "ObjectFilter", "Limit", "Offset", "IdCursor"]

T = TypeVar("T")
_OPTIONS = orjson.OPT_NON_STR_KEYS | orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_UTC_Z
CURSOR_QUERY = "next_cursor of the previous page: continue after its last row (offset counts from there)"
# the query parameters the id-ordered listings share
ActionFilter = Annotated[Name | None, Query(description="only rows of this action")]
ObjectFilter = Annotated[Name | None, Query(description="only rows of this object")]
Limit = Annotated[int, Query(ge=1, le=1000)]
Offset = Annotated[int, Query(ge=0, le=2**62)]


def _cursor(value: str | None) -> str | None:
    if value is not None and int(value) > MAX_ID:  # the pattern admits 19 digits: up to 10**19 - 1
        raise PydanticCustomError("cursor", "must be a row id, at most 2**63 - 1 = {max}, got {got}", {"max": MAX_ID, "got": value})
    return value


# a row id (0: from the start) in one spelling, within the 64-bit ids the store holds
IdCursor = Annotated[str | None, AfterValidator(_cursor), Query(pattern=r"^(0|[1-9][0-9]{0,18})$", description=CURSOR_QUERY)]


@dataclass(frozen=True)
class Page(Generic[T]):
    """The rows of one page as JSON, the last row's key and whether more rows follow."""

    parts: list[bytes]
    last_key: T | None
    more: bool


def encode_row(value: Any, unreadable: Callable[[Any], Any] | None = None) -> bytes:
    """``value`` as JSON bytes: orjson, else the standard library (integers over 64 bits, nesting
    beyond orjson's 255 levels), else ``unreadable(value)`` (a row nested beyond Python's own
    limit, stored before the JSON limits existed): no stored row can break a listing."""
    try:
        return orjson.dumps(value, option=_OPTIONS)
    except TypeError:
        pass
    try:
        return json.dumps(value, default=str, separators=(",", ":")).encode()
    except (RecursionError, ValueError):
        if unreadable is None:
            raise
        return orjson.dumps(unreadable(value), option=_OPTIONS)


def paginate(rows: Iterable[T], encode: Callable[[T], bytes], key: Callable[[T], Any], limit: int, budget: int) -> Page[Any]:
    """Encode ``rows`` (read lazily: the iterable may hold more than ``limit``) until ``limit``
    rows or the byte ``budget``; ``more`` tells whether another row followed."""
    parts: list[bytes] = []
    size, last = 0, None
    it: Iterator[T] = iter(rows)
    for row in it:
        if len(parts) == limit:
            return Page(parts, last, True)
        data = encode(row)
        if parts and size + len(data) > budget:
            return Page(parts, last, True)
        parts.append(data)
        size += len(data) + 1
        last = key(row)
    return Page(parts, last, False)


def page_response(name: str, page: Page[Any], **fields: Any) -> Response:
    """``{"<name>": [rows], **fields, "next_cursor": ...}`` from the encoded rows (nothing re-encoded)."""
    cursor = str(page.last_key) if page.more and page.last_key is not None else None
    tail = orjson.dumps({**fields, "next_cursor": cursor}, option=_OPTIONS)
    body = b'{"' + name.encode() + b'":[' + b",".join(page.parts) + b"]," + tail[1:]
    return Response(body, media_type="application/json")
