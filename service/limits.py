"""Limits on the work one client can cause: the refusal they answer with, and the checks of
free-form JSON stored as given. Every limit is a setting (service.settings) or a spec limit
(rules.spec_check.SPEC_LIMITS); docs/security.md lists them."""

from __future__ import annotations

import json
from typing import Any

import orjson

from execplain.rules.errors import ExecplainError

__all__ = ["LimitReached", "json_depth", "check_free_json"]


class LimitReached(ExecplainError):
    """A request over one of the service's limits: answered ``status`` (413, 422 or 429) with
    ``code`` and, for a limit that frees up with time, ``Retry-After: retry_after_s``."""

    def __init__(
        self, message: str, *, field: str | None, status: int = 429, code: str = "too_many", retry_after_s: int | None = None
    ) -> None:
        super().__init__(message, field=field)
        self.status, self.code, self.retry_after_s = status, code, retry_after_s


def json_depth(value: Any, stop_at: int) -> int:
    """How deep ``value`` nests (a scalar 0, ``{}`` and ``[]`` 1), counted without recursion and
    no further than ``stop_at + 1`` (enough to tell that it is over)."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        v, depth = stack.pop()
        if isinstance(v, dict):
            children: Any = v.values()
        elif isinstance(v, list):
            children = v
        else:
            continue
        deepest = max(deepest, depth)
        if depth > stop_at:
            return depth
        stack.extend((c, depth + 1) for c in children if isinstance(c, (dict, list)))
    return deepest


def check_free_json(value: Any, field: str, max_depth: int, max_bytes: int) -> None:
    """LimitReached (422, naming ``field``) when ``value`` nests deeper than ``max_depth`` or
    takes more than ``max_bytes`` as JSON: what is stored as given must be readable back by every
    listing, whose encoder (orjson) stops at 255 levels."""
    depth = json_depth(value, max_depth)
    if depth > max_depth:
        raise LimitReached(f"nested deeper than {max_depth} levels (EXECPLAIN_MAX_JSON_DEPTH)", field=field, status=422, code="too_deep")
    try:
        size = len(orjson.dumps(value, option=orjson.OPT_NON_STR_KEYS))
    except TypeError:  # beyond orjson (an integer over 64 bits): size it as the store writes it
        size = len(json.dumps(value).encode())
    if size > max_bytes:
        raise LimitReached(
            f"{size} bytes as JSON; at most {max_bytes} (EXECPLAIN_MAX_JSON_BYTES)", field=field, status=422, code="too_large"
        )
