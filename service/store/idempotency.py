"""Retry-safe writes: the first answer to a request with an ``Idempotency-Key`` is stored in the
same transaction as what it wrote, so after a crash either both exist (a retry gets the stored
answer) or neither (a retry writes, once). The unique (endpoint, key) constraint settles
concurrent duplicates: the loser's transaction rolls back and it answers the winner's result."""

from __future__ import annotations

import contextlib
import hashlib
import json
import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any
from urllib.parse import parse_qsl, urlencode

import orjson
from sqlalchemy import insert, select
from sqlalchemy.engine import Connection
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from .db import Database
from .tables import IdempotencyRow

__all__ = [
    "IdempotentRequest",
    "StoredAnswer",
    "KeyTaken",
    "fingerprint",
    "find",
    "lookup",
    "save",
    "idempotent_write",
]

_LONG_DIGITS = re.compile(rb"[0-9]{20}")  # every integer orjson cannot read exactly (beyond 2**64 - 1) has 20 digits or more


@dataclass(frozen=True)
class IdempotentRequest:
    """A write's endpoint (method and path), its client-chosen key and the request's fingerprint."""

    endpoint: str
    key: str
    fingerprint: str

    def same_as(self, stored: str) -> bool:
        """Whether a stored fingerprint is this request's."""
        return stored == self.fingerprint


@dataclass(frozen=True)
class StoredAnswer:
    """The answer first given to (endpoint, key)."""

    fingerprint: str
    status_code: int
    body: Any


class KeyTaken(Exception):
    """(endpoint, key) already has an answer: replay it (same fingerprint) or refuse the reuse."""

    def __init__(self, request: IdempotentRequest, answer: StoredAnswer) -> None:
        super().__init__(f"idempotency key {request.key!r} of {request.endpoint} already answered")
        self.request, self.answer = request, answer


def fingerprint(query: bytes, body: bytes) -> str:
    """SHA-256 of the query (parameters sorted) and the body as canonical JSON (keys sorted, no
    spacing): a retry that rebuilds the same request, with its keys in another order or other
    whitespace, is the same request. Numbers compare by value exactly: orjson reads an integer
    beyond 64 bits as a float (2**70 and 2**70 + 1 alike), so a body with one (a run of 20 or more
    digits) is read by the standard library, whose integers are exact. A body that is not JSON is
    taken byte for byte."""

    try:
        query = urlencode(sorted(parse_qsl(query.decode("latin-1"), keep_blank_values=True))).encode()
        if _LONG_DIGITS.search(body) is not None:
            canonical = b"exact:" + json.dumps(json.loads(body), sort_keys=True, separators=(",", ":")).encode()
        else:
            canonical = orjson.dumps(orjson.loads(body), option=orjson.OPT_SORT_KEYS) if body else b""
    except (orjson.JSONDecodeError, orjson.JSONEncodeError, UnicodeDecodeError, ValueError, RecursionError):
        canonical = b"raw:" + body
    return hashlib.sha256(query + b"\n" + canonical).hexdigest()


def find(conn: Connection, request: IdempotentRequest) -> StoredAnswer | None:
    """The stored answer of (endpoint, key), if any (inside the caller's transaction)."""
    row = conn.execute(
        select(IdempotencyRow.fingerprint, IdempotencyRow.status_code, IdempotencyRow.response).where(
            IdempotencyRow.endpoint == request.endpoint, IdempotencyRow.key == request.key
        )
    ).first()
    return None if row is None else StoredAnswer(row[0], int(row[1]), row[2])


def lookup(db: Database, request: IdempotentRequest) -> StoredAnswer | None:
    """The stored answer, read in a transaction of its own (blocking)."""
    with db.engine.connect() as conn:
        return find(conn, request)


def save(conn: Connection, request: IdempotentRequest, status_code: int, body: Any) -> None:
    """Store the answer (JSON-able ``body``) in the caller's transaction; an IntegrityError when
    a concurrent duplicate stored one first."""
    conn.execute(
        insert(IdempotencyRow).values(
            endpoint=request.endpoint, key=request.key, fingerprint=request.fingerprint, status_code=status_code, response=body
        )
    )


@contextlib.contextmanager
def idempotent_write(db: Database, request: IdempotentRequest | None) -> Iterator[Session]:
    """``db.write()`` that raises KeyTaken when (endpoint, key) is answered already, before the
    work or, when a concurrent duplicate committed first, instead of the unique-key violation
    (the transaction, and so everything it wrote, is rolled back)."""
    try:
        with db.write() as session:
            if request is not None:
                answer = find(session.connection(), request)
                if answer is not None:
                    raise KeyTaken(request, answer)
            yield session
    except IntegrityError:
        answer = lookup(db, request) if request is not None else None
        if answer is None:
            raise
        raise KeyTaken(request, answer) from None  # type: ignore[arg-type]
