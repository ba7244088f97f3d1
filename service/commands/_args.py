"""What every subcommand shares: its error type, JSON arguments, and errors named by their flag."""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from execplain.rules.errors import ExecplainError

__all__ = ["CliError", "json_argument", "flag_names", "SHARED_FLAGS"]


class CliError(ExecplainError):
    """A bad command-line argument."""


def json_argument(text: str, name: str) -> Any:
    """Parse a JSON command-line argument, rejecting NaN/Infinity, with a clear error."""

    def reject(const: str) -> float:
        raise ValueError(f"{const} is not a finite number")

    try:
        return json.loads(text, parse_constant=reject)
    except (json.JSONDecodeError, ValueError) as exc:
        raise CliError(f"invalid JSON: {exc}", field=name) from None


SHARED_FLAGS = {"seed": "--seed"}  # a core error's field -> the flag, for arguments every command names alike


@contextmanager
def flag_names(**flags: str) -> Iterator[None]:
    """Core errors name the argument (``tau``); on the command line the error names its flag (``--tau``)."""
    try:
        yield
    except ExecplainError as exc:
        if exc.field in flags:
            exc.field = flags[exc.field]
        raise
