"""The one rule for names that cross an edge: actions, objects, robot ids and sources.

A name is 1 to 64 characters of ``A-Z a-z 0-9 _ . -``, starting with a letter or a digit: no
space, no control character, nothing that ASP (``%``, ``.`` at the end of a line, ``:-``), PDDL
(``;``, parentheses) or a file system (``/``) reads as syntax. An action name is in addition an
ASP constant (:data:`execplain.rules.spec_types.ASP_NAME`), since it is written into the program clingo
grounds. REST, the CLI, JSONL files and the Python API all check names here; the writers
(:mod:`execplain.rules.asp`, :mod:`execplain.rules.pddl`, :mod:`execplain.rules.words`) quote whatever they emit as well
(:func:`quoted`), a second wall for a name that reached them some other way.
"""

from __future__ import annotations

import json
import re
from typing import Any

from .errors import ExecplainError, InputError

__all__ = ["NAME_MAX_CHARS", "NAME_PATTERN", "TEXT_MAX_CHARS", "check_name", "check_text", "is_name", "name_problem", "quoted"]

NAME_MAX_CHARS = 64
NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$"  # the same rule as a JSON-schema pattern (no newline before $ there)
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.\-]*")
_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]")
TEXT_MAX_CHARS = 256  # a free-text provenance string (a model kept elsewhere, named by the caller)


def name_problem(value: Any) -> str | None:
    """Why ``value`` is not a name (a sentence), or None when it is one."""
    if not isinstance(value, str):
        return f"expected a string, got {type(value).__name__}"
    if not value.strip():
        return "must not be empty or blank (omit the field to name nothing)"
    if len(value) > NAME_MAX_CHARS:
        return f"must be at most {NAME_MAX_CHARS} characters, got {len(value)}"
    if _NAME.fullmatch(value) is None:
        bad = next((c for c in value if not (c.isascii() and (c.isalnum() or c in "_.-"))), value[0])
        return (
            f"{quoted(bad)} is not allowed here: a name is letters, digits, '_', '.' and '-', starting with a letter or a digit "
            f"(got {quoted(value[:40])})"
        )
    return None


def is_name(value: Any) -> bool:
    """Whether ``value`` is a name by the rule of this module."""
    return name_problem(value) is None


def check_name(value: Any, field: str, *, error: type[ExecplainError] = InputError) -> str:
    """``value`` if it is a name, else ``error`` naming ``field`` and what is wrong."""
    problem = name_problem(value)
    if problem is not None:
        raise error(problem, field=field)
    return value


def check_text(value: Any, field: str, *, error: type[ExecplainError] = InputError, max_chars: int = TEXT_MAX_CHARS) -> str:
    """``value`` if it is a one-line text of at most ``max_chars`` without control characters."""
    if not isinstance(value, str):
        raise error(f"expected a string, got {type(value).__name__}", field=field)
    if len(value) > max_chars:
        raise error(f"must be at most {max_chars} characters, got {len(value)}", field=field)
    m = _CONTROL.search(value)
    if m is not None:
        raise error(f"control character {quoted(m.group())} at position {m.start()} is not allowed", field=field)
    return value


def quoted(text: str) -> str:
    """``text`` as it may appear inside a comment or a sentence of a written program: a name as it
    is, anything else as a JSON string of printable ASCII (newlines, ``%``-free line breaks and
    non-ASCII as escapes), so no input can end a comment or start a rule."""
    if _NAME.fullmatch(text) is not None:
        return text
    return json.dumps(text, ensure_ascii=True).replace("\x7f", "\\u007f")
