"""What the routes do, between the HTTP layer and the core, one module per route area (the
routes stay thin: parse, call one of these, answer). Blocking (called from FastAPI's threadpool
or, for sub-millisecond work, the event loop); no HTTP types here. Every name is re-exported so
``from execplain.service.api import operations as ops; ops.learn(...)`` keeps working."""

from ..errors import Conflict, NotFound
from .actions import action_public, register_action
from .experiences import remember, store_experiences, validate_experiences
from .models import export, learn, model_entry, model_public
from .parameters import check_parameters
from .reasoning import diagnose, explain, predict
from .samples import Drawn, draw, get_sample, sample, sample_response, sampler_of, store_drawn, why

__all__ = [
    "Conflict",
    "Drawn",
    "NotFound",
    "action_public",
    "check_parameters",
    "diagnose",
    "draw",
    "explain",
    "export",
    "get_sample",
    "learn",
    "model_entry",
    "model_public",
    "predict",
    "register_action",
    "remember",
    "sample",
    "sample_response",
    "sampler_of",
    "store_drawn",
    "store_experiences",
    "validate_experiences",
    "why",
]
