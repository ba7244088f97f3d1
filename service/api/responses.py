"""JSON responses rendered by orjson (several times faster than the standard library's encoder on
our bodies, and it writes NaN as null, so a response is always valid JSON)."""

from __future__ import annotations

from typing import Any

import orjson
from starlette.responses import JSONResponse

__all__ = ["OrjsonResponse", "dumps"]

_OPTIONS = orjson.OPT_NON_STR_KEYS | orjson.OPT_SERIALIZE_NUMPY


def dumps(content: Any) -> bytes:
    """``content`` as JSON bytes (numpy arrays and scalars included)."""
    return orjson.dumps(content, option=_OPTIONS)


class OrjsonResponse(JSONResponse):
    """A JSONResponse rendered by orjson."""

    def render(self, content: Any) -> bytes:
        return dumps(content)
