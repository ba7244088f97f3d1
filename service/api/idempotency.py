"""The ``Idempotency-Key`` header on writes: a request carrying a key already answered gets the
stored answer again (header ``Idempotent-Replayed: true``) and writes nothing; the same key with
a different query or body is refused (422). Answers are kept in the database
(:mod:`execplain.service.store.idempotency`), committed with the write they answer."""

from __future__ import annotations

import re
from typing import Annotated, Any

from fastapi import Depends, FastAPI, Request
from starlette.concurrency import run_in_threadpool

from execplain.rules.errors import InputError

from ..store.idempotency import IdempotentRequest, KeyTaken, fingerprint, lookup
from .errors import error_body
from .responses import OrjsonResponse

__all__ = ["HEADER", "IDEMPOTENT", "IdempotencyDep", "idempotency_key", "install_idempotency", "public"]

HEADER = "Idempotency-Key"
_VALID = re.compile(r"[\x21-\x7e]{1,255}")
# the header in the OpenAPI document of every write (openapi_extra lists are appended); the
# endpoints read it themselves, so it costs no parameter parsing per request
IDEMPOTENT: dict[str, Any] = {
    "parameters": [
        {
            "name": HEADER,
            "in": "header",
            "required": False,
            "schema": {"type": "string", "minLength": 1, "maxLength": 255, "pattern": "^[\\x21-\\x7e]+$"},
            "description": "a client-chosen unique key (e.g. a UUID): a retry with the same key and body answers the first result "
            "(header Idempotent-Replayed: true) and writes nothing again; the same key with another body is 422",
        }
    ]
}


async def idempotency_key(request: Request) -> IdempotentRequest | None:
    """The request's key with its fingerprint (None without the header); raises KeyTaken when
    the key was answered already, so the endpoint does no work."""
    keys = request.headers.getlist("idempotency-key")
    if not keys:
        return None
    if len(keys) > 1:  # which one the client meant is unknowable: answering by either could replay the wrong request
        raise InputError(f"given {len(keys)} times; send one key per request", field=HEADER)
    key = keys[0]
    if not _VALID.fullmatch(key):
        raise InputError("must be 1 to 255 visible ASCII characters (e.g. a UUID)", field=HEADER)
    body = await request.body()
    query = request.scope.get("query_string", b"")
    idem = IdempotentRequest(f"{request.method} {request.scope['path']}", key, fingerprint(query, body))
    answer = await run_in_threadpool(lookup, request.app.state.services.db, idem)
    if answer is not None:
        raise KeyTaken(idem, answer)
    return idem


IdempotencyDep = Annotated[IdempotentRequest | None, Depends(idempotency_key)]


def public(schema: Any, data: Any) -> Any:
    """``data`` as the JSON the response model gives: what is stored with a key and answered."""
    return schema.model_validate(data).model_dump(mode="json", by_alias=True)


def install_idempotency(app: FastAPI) -> None:
    """Answer KeyTaken: the stored answer again, or 422 when the key came with another request."""

    @app.exception_handler(KeyTaken)
    async def key_taken(_: Request, exc: KeyTaken) -> OrjsonResponse:
        if not exc.request.same_as(exc.answer.fingerprint):
            return OrjsonResponse(
                error_body(
                    f"this {HEADER} was used before with a different request to {exc.request.endpoint}; use a new key for a new request",
                    HEADER,
                    "idempotency_key_reused",
                ),
                status_code=422,
            )
        return OrjsonResponse(exc.answer.body, status_code=exc.answer.status_code, headers={"Idempotent-Replayed": "true"})
