"""The service's log: records are appended to a queue by the request (no lock, no I/O, no thread
wake-up) and a writer thread formats and writes what arrived every ``poll_s`` seconds in one
write, so the access log costs the event loop almost nothing."""

from __future__ import annotations

import atexit
import collections
import logging
import sys
import threading
from typing import IO, Any

__all__ = ["BufferedHandler", "configure_logging"]


class BufferedHandler(logging.Handler):
    """Queues records; a daemon thread writes them to ``stream`` every ``poll_s`` seconds (and at exit)."""

    def __init__(self, stream: IO[str], poll_s: float = 0.05) -> None:
        super().__init__()
        self.stream, self.poll_s = stream, poll_s
        self._records: collections.deque[logging.LogRecord] = collections.deque()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="execplain-log", daemon=True)
        self._thread.start()

    def handle(self, record: logging.LogRecord) -> bool:
        self._records.append(record)  # deque.append is atomic: no handler lock on the request path
        return True

    def emit(self, record: logging.LogRecord) -> None:
        self._records.append(record)

    def _run(self) -> None:
        while not self._stop.wait(self.poll_s):
            self.drain()

    def drain(self) -> None:
        """Format and write every queued record (one write, one flush)."""
        lines = []
        while True:
            try:
                record = self._records.popleft()
            except IndexError:
                break
            try:
                lines.append(self.format(record))
            except Exception:  # a record that cannot be formatted is reported, not fatal
                self.handleError(record)
        if lines:
            try:
                self.stream.write("\n".join(lines) + "\n")
                self.stream.flush()
            except (OSError, ValueError):  # stream closed at shutdown
                pass

    def close(self) -> None:
        self._stop.set()
        self._thread.join(1)
        self.drain()
        super().close()


_handler: BufferedHandler | None = None


def configure_logging(level: str, stream: IO[str] | None = None) -> Any:
    """execplain's loggers to ``stream`` (stderr), one line each (access lines are JSON objects)."""
    global _handler
    if _handler is not None:
        _handler.close()
    _handler = BufferedHandler(stream or sys.stderr)
    _handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s %(message)s"))
    atexit.register(_handler.close)  # write what is queued before the process ends
    # the format names none of these: skip looking them up for every record (and the caller's
    # file and line, a walk up the stack per record)
    logging.logThreads, logging.logProcesses, logging.logMultiprocessing = False, False, False
    logging._srcfile = None
    root = logging.getLogger("execplain")
    root.handlers[:] = [_handler]
    root.setLevel(level.upper())
    root.propagate = False
    return _handler
