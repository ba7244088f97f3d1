"""What every fuzzed answer must be, shared by the fuzz modules: no 5xx, within the time limit, no
traceback in the server's log, and a 4xx whose JSON body is ``{"detail": {"field", "message",
"code"}}`` naming the field.

The log is captured from the ``execplain`` and ``uvicorn`` loggers (their children propagate to
them) in process; a served run reads the server's log file instead.
"""

from __future__ import annotations

import json
import logging
import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["MAX_RESPONSE_S", "LogCapture", "answer_problems", "budget", "traceback_lines", "report"]

MAX_RESPONSE_S = 5.0
_LOGGERS = ("execplain", "uvicorn", "uvicorn.error", "uvicorn.asgi", "starlette", "fastapi")


def budget(name: str, default: int) -> int:
    """An example budget from the environment variable ``name`` (CI runs the default)."""
    return max(1, int(os.environ.get(name, str(default))))


class LogCapture(logging.Handler):
    """Keeps every record of WARNING or above that the server's loggers emit, with its traceback."""

    def __init__(self) -> None:
        super().__init__(level=logging.WARNING)
        self.lines: list[str] = []
        self.setFormatter(logging.Formatter("%(levelname)s %(name)s %(message)s"))

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.lines.append(self.format(record))
        except Exception:  # a record that cannot be formatted is itself worth seeing
            self.lines.append(f"{record.levelname} {record.name} <unformattable: {record.msg!r}>")

    @contextmanager
    def installed(self) -> Iterator[LogCapture]:
        loggers = [logging.getLogger(name) for name in _LOGGERS]
        for lg in loggers:
            lg.addHandler(self)
        try:
            yield self
        finally:
            for lg in loggers:
                lg.removeHandler(self)

    def since(self, mark: int) -> str:
        return "\n".join(self.lines[mark:])


def traceback_lines(log: str) -> str | None:
    """The last frames and the exception of the first traceback in ``log`` (None if there is none)."""
    at = log.find("Traceback (most recent call last)")
    if at < 0:
        return None
    block = log[at:].splitlines()
    end = next(
        (i for i, line in enumerate(block[1:], 1) if line and not line.startswith((" ", "Traceback", "During", "The above"))),
        len(block) - 1,
    )
    return "\n".join(block[max(1, end - 3) : end + 1])


_COLLECT = os.environ.get("EXECPLAIN_FUZZ_COLLECT")  # a file: record every failure there instead of stopping at the first


def report(request: str, problems: list[str]) -> None:
    """Fail on ``problems``; with EXECPLAIN_FUZZ_COLLECT set, append them (one JSON line) to that file and go on."""
    if not problems:
        return
    if _COLLECT:
        with open(_COLLECT, "a") as fh:
            fh.write(json.dumps({"request": request[:2000], "problems": problems}) + "\n")
        return
    raise AssertionError(request[:1500] + ":\n" + "\n".join(problems))


_FIELDLESS = {401, 405}  # auth and method answers name no input field


def answer_problems(status: int, body: bytes, elapsed_s: float, log: str, *, need_field: bool = True) -> list[str]:
    """Every way the answer (status, body bytes, seconds, the server's log meanwhile) breaks the property."""
    problems = []
    if status >= 500:
        problems.append(f"{status}: {body[:200]!r}")
    if elapsed_s > MAX_RESPONSE_S:
        problems.append(f"answered in {elapsed_s:.1f} s (limit {MAX_RESPONSE_S:.0f} s)")
    tb = traceback_lines(log)
    if tb is not None:
        problems.append(f"traceback in the server's log:\n{tb}")
    elif re.search(r"^(ERROR|CRITICAL) ", log, re.M):
        problems.append(f"error in the server's log: {log[:300]}")
    if 400 <= status < 500:
        problems.extend(_error_body_problems(status, body, need_field and status not in _FIELDLESS))
    return problems


def _error_body_problems(status: int, body: bytes, need_field: bool) -> list[str]:
    try:
        doc: Any = json.loads(body)
    except ValueError:
        return [f"{status} body is not JSON: {body[:200]!r}"]
    detail = doc.get("detail") if isinstance(doc, dict) else None
    if not isinstance(detail, dict) or not {"field", "message", "code"} <= detail.keys():
        return [f"{status} body is not {{detail: {{field, message, code}}}}: {body[:200]!r}"]
    if status == 404 and detail["field"] is None and detail["message"] == "Not Found":
        return []  # no route matched the path (a ".." segment): there is no field to name
    if need_field and not (isinstance(detail["field"], str) and detail["field"]):
        return [f"{status} names no field: {body[:200]!r}"]
    return []
