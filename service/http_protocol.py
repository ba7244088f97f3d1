"""The HTTP/1.1 protocol ``execplain serve`` runs: uvicorn's h11 protocol (whose header block
is bounded by ``h11_max_incomplete_event_size``, where httptools has no bound) with a deadline on
the request head: a connection whose request line and headers have not arrived in full
``header_timeout_s`` seconds after it opened, or after its last response, is closed (uvicorn
bounds only the idle time after a response, so a client that sends nothing, or half a header,
would hold its connection for ever)."""

from __future__ import annotations

import asyncio
from typing import Any

import h11
from uvicorn.protocols.http.h11_impl import H11Protocol

__all__ = ["GuardedH11Protocol", "TIMEOUT_RESPONSE"]

TIMEOUT_RESPONSE = b"HTTP/1.1 408 Request Timeout\r\ncontent-type: text/plain\r\ncontent-length: 0\r\nconnection: close\r\n\r\n"


def _header_timeout_s() -> float:
    from .settings import get_settings  # deferred: the settings read the environment once, in the worker

    return get_settings().header_timeout_s


class GuardedH11Protocol(H11Protocol):
    """uvicorn's H11Protocol, closing a connection whose request head is late (408, then close)."""

    header_timeout_s: float | None = None  # read from the settings at the first connection

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._head_timer: asyncio.TimerHandle | None = None

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        self._arm()

    def data_received(self, data: bytes) -> None:
        super().data_received(data)
        if self.conn.their_state is not h11.IDLE:  # the head has arrived: the body has its own deadline
            self._disarm()

    def on_response_complete(self) -> None:
        super().on_response_complete()
        if not self.transport.is_closing():
            self._arm()

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        super().connection_lost(exc)

    def _arm(self) -> None:
        self._disarm()
        if GuardedH11Protocol.header_timeout_s is None:
            GuardedH11Protocol.header_timeout_s = _header_timeout_s()
        self._head_timer = self.loop.call_later(GuardedH11Protocol.header_timeout_s, self._head_late)

    def _disarm(self) -> None:
        if self._head_timer is not None:
            self._head_timer.cancel()
            self._head_timer = None

    def _head_late(self) -> None:
        self._head_timer = None
        if self.conn.their_state is h11.IDLE and not self.transport.is_closing():
            self.transport.write(TIMEOUT_RESPONSE)
            self.transport.close()
