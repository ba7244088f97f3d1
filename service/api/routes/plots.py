"""A model version's pictures as PNG: F's success map with R's accepted region, and the training
points as in the paper's Fig. 3 / Fig. 4. Versions are immutable, so each picture is rendered
once per app and served from memory afterwards."""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from typing import Annotated, Any

from fastapi import APIRouter, Path, Request
from fastapi.responses import Response

from execplain.reasoning.plots import SuccessMapUnavailable, severe_map_png, success_map_png, training_points_png

from ...schemas.common import ERRORS, MAX_ID, ErrorResponse, PathId
from ...store import crud
from .. import operations as ops
from ..deps import Services, ServicesDep
from ..errors import Conflict

router = APIRouter(prefix="/v1/models/{model_id}/plots", tags=["models"])

ModelId = Annotated[PathId, Path(ge=1, le=MAX_ID, description="model id")]
PNG: dict[int | str, dict[str, Any]] = {
    200: {"content": {"image/png": {}}, "description": "a PNG image"},
    409: {"model": ErrorResponse, "description": "no such picture for this action"},
    **ERRORS,
}
CACHE_HEADERS = {"Cache-Control": "private, max-age=3600"}


class PngCache:
    """Rendered PNGs by (model id, picture), least recently used dropped beyond ``size``; one
    render at a time (matplotlib's font cache is shared), a second caller waits for the first."""

    def __init__(self, size: int = 64) -> None:
        self.size = size
        self._items: OrderedDict[tuple[int, str], bytes] = OrderedDict()
        self._lock = threading.Lock()
        self._render = threading.Lock()

    def get(self, key: tuple[int, str], render: Callable[[], bytes]) -> bytes:
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return self._items[key]
        with self._render:
            with self._lock:
                if key in self._items:
                    return self._items[key]
            png = render()
            with self._lock:
                self._items[key] = png
                while len(self._items) > self.size:
                    self._items.popitem(last=False)
            return png


def _cache(request: Request) -> PngCache:
    state = request.app.state
    cache = getattr(state, "png_cache", None)
    if cache is None:  # first use; a race only builds a second empty cache
        cache = state.png_cache = PngCache(request.app.state.services.settings.model_cache_size * 2)
    return cache


def _training(services: Services, row: Any) -> list[dict[str, Any]]:
    with services.db.session() as session:
        return crud.experiences_by_ids(session, row.experience_ids)


def _title(row: Any) -> str:
    return f"model {row.id}: {row.action}" + (f" / {row.object}" if row.object else "") + f" v{row.version}"


def _png(request: Request, services: Services, model_id: int, picture: str) -> Response:
    row, model = ops.model_entry(services, model_id)

    timing: list[str] = []

    def render() -> bytes:
        wall, cpu = time.perf_counter(), time.thread_time()
        experiences = _training(services, row)
        if picture == "success_map":
            png = success_map_png(model, experiences, _title(row))
        elif picture == "severe_map":
            png = severe_map_png(model, experiences, _title(row))
        else:
            png = training_points_png(model.spec, experiences, f"model {row.id} v{row.version}: training experiences")
        timing.append(f"render;dur={(time.perf_counter() - wall) * 1e3:.1f}, cpu;dur={(time.thread_time() - cpu) * 1e3:.1f}")
        return png

    try:
        png = _cache(request).get((model_id, picture), render)
    except SuccessMapUnavailable as exc:
        raise Conflict(str(exc), field="model_id") from None
    # Server-Timing: how long this request rendered (wall and this thread's CPU), or a cache hit
    return Response(png, media_type="image/png", headers={**CACHE_HEADERS, "Server-Timing": timing[0] if timing else "cache;desc=hit"})


@router.get("/success_map.png", response_class=Response, responses=PNG)
def success_map(model_id: ModelId, request: Request, services: ServicesDep) -> Response:
    """F's predicted success over two parameter dimensions with R's accepted region outlined
    (grasps: dx-dz and dx-dy at the median training context; pulls: object-goal x by duration)."""
    return _png(request, services, model_id, "success_map")


@router.get("/severe_map.png", response_class=Response, responses=PNG)
def severe_map(model_id: ModelId, request: Request, services: ServicesDep) -> Response:
    """The severity model S's predicted severe risk over the success map's grid, with R's accepted
    region outlined and guided's bound dashed (409 for a model without S: no severe failure seen)."""
    return _png(request, services, model_id, "severe_map")


@router.get("/training_points.png", response_class=Response, responses=PNG)
def training_points(model_id: ModelId, request: Request, services: ServicesDep) -> Response:
    """The model's training experiences as in the paper's Fig. 3 (grasp offsets) or Fig. 4 (pulls):
    green successes, red failures, x for severe failures."""
    return _png(request, services, model_id, "training_points")
