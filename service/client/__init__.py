"""A typed Python client of the execplain REST service, for robots and scripts.

    from execplain.client import Client

    with Client("http://127.0.0.1:8000", api_key=None) as c:
        result = c.sample(1, {"handle_min": [0.78, -0.12, 0.55], "handle_max": [0.80, 0.12, 0.57]}, count=3, seed=0)
        for s in result.samples:
            print(s.parameters, s.success_mean)
        print(c.explain(1, context, result.samples[0].parameters).text)

Answers are frozen dataclasses (:mod:`execplain.client._types`); errors are the project's
(:class:`execplain.rules.errors.InputError` with the server's ``field``, :class:`~execplain.rules.errors.SamplingError`, ...)
or the client's own (:class:`NotFoundError`, :class:`AuthError`, :class:`ServiceError`).
"""

from ._client import (
    DEFAULT_DEADLINE_S,
    RETRY_STATUSES,
    AuthError,
    Client,
    ClientError,
    ConflictError,
    DeadlineExceeded,
    NotFoundError,
    Retry,
    SamplerOptions,
    ServiceError,
    error_from_response,
)
from ._types import (
    Cause,
    Condition,
    Correction,
    Counterfactual,
    Diagnosis,
    Explanation,
    LiteralExplanation,
    Mode,
    Model,
    Page,
    Precondition,
    Prediction,
    Quantity,
    Rejected,
    Sample,
    SampleResult,
    SampleSummary,
    SampleWhy,
    Violation,
)

__all__ = [
    "SamplerOptions",
    "AuthError",
    "Cause",
    "Client",
    "ClientError",
    "Condition",
    "ConflictError",
    "Correction",
    "Counterfactual",
    "Diagnosis",
    "Explanation",
    "LiteralExplanation",
    "Mode",
    "Model",
    "NotFoundError",
    "Page",
    "Precondition",
    "Prediction",
    "Quantity",
    "RETRY_STATUSES",
    "Rejected",
    "Sample",
    "SampleResult",
    "SampleSummary",
    "SampleWhy",
    "ServiceError",
    "DeadlineExceeded",
    "Retry",
    "DEFAULT_DEADLINE_S",
    "Violation",
    "error_from_response",
]
