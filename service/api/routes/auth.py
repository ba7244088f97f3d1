"""Whether a request's API key is accepted, without writing anything: a client (the dashboard's
key prompt) checks a key when it is entered, not at its first write."""

from __future__ import annotations

from fastapi import APIRouter

from ...schemas import AuthCheck
from ...schemas.common import ErrorResponse
from ..deps import SettingsDep, WriteAccess

router = APIRouter(prefix="/v1/auth", tags=["auth"])


@router.get(
    "/check",
    response_model=AuthCheck,
    dependencies=[WriteAccess],
    responses={401: {"model": ErrorResponse, "description": "missing or wrong API key (detail.field: X-API-Key)"}},
)
async def check_key(settings: SettingsDep) -> AuthCheck:
    """200 when the request's key (X-API-Key, or Authorization: Bearer) is the one writes need, or
    the server needs none; 401 with the usual error body otherwise. Writes nothing."""
    return AuthCheck(key_required=bool(settings.api_key is not None and settings.api_key.get_secret_value()))
