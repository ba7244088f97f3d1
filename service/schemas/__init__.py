"""Request and response bodies of the REST API (pydantic), one module per area.

Error bodies are always ``{"detail": {"field": str | null, "message": str, "code": str, ...}}``;
see :class:`execplain.service.schemas.common.ErrorResponse`.
"""

from .actions import ActionPublic, ActionsPublic
from .common import AuthCheck, ErrorDetail, ErrorResponse, Health
from .experiences import ExperienceIds, ExperienceRecord, ExperiencesCreate, ExperiencesPublic
from .explanations import DiagnosisPublic, ExplanationPublic
from .models import ModelCreate, ModelPublic, ModelsPublic
from .reasoning import (
    DiagnoseRequest,
    ExplainRequest,
    PredictRequest,
    PredictResponse,
    SampleRequest,
    SampleResponse,
    SampleWhy,
    StoredSample,
)
from .sim import ExecuteRequest, ExecuteResponse, ExperimentRequest, JobCreated, JobPublic, ScenarioPublic, WorldPublic

__all__ = [
    "ActionPublic",
    "ActionsPublic",
    "AuthCheck",
    "ErrorDetail",
    "ErrorResponse",
    "Health",
    "ExperienceIds",
    "ExperienceRecord",
    "ExperiencesCreate",
    "ExperiencesPublic",
    "ModelCreate",
    "ModelPublic",
    "ModelsPublic",
    "DiagnoseRequest",
    "ExplainRequest",
    "PredictRequest",
    "PredictResponse",
    "SampleRequest",
    "SampleResponse",
    "SampleWhy",
    "StoredSample",
    "DiagnosisPublic",
    "ExplanationPublic",
    "ExecuteRequest",
    "ExecuteResponse",
    "ExperimentRequest",
    "JobCreated",
    "JobPublic",
    "ScenarioPublic",
    "WorldPublic",
]
