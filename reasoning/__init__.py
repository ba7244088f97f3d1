"""The execution model M = (R, F, S) as a library: learn it from experiences, sample parameters by
Algorithm 2, explain clingo's verdicts, diagnose failures, export the rules.

    from execplain.reasoning import ExecutionModel, learn_model, sample_parameters, explain, diagnose, export

The verbs are functions over an :class:`ExecutionModel` (the names the CLI uses); see the
README's "Python API" section for a session.
"""

from .counterfactual import Counterfactual
from .diagnose import Cause, Correction, Diagnosis, diagnose
from .explain import Explanation, LiteralExplanation, explain
from .export import FORMATS, export
from .grounding import Evaluation, Grounding, ModelView
from .model import MODEL_FORMAT, MODEL_SCHEMA_VERSION, CheckResult, ExecutionModel, learn_model
from .plan import Plan
from .sample import Rejection, Sample, SampleResult, sample_parameters
from .samplers import METHODS, Algorithm2, Guided, Sampler, sampler_for
from .severity import DEFAULT_MAX_SEVERE_RISK, fit_severity_model, severe_risk
from .sparse import SparseSuccessModel
from .success import DEFAULT_NOISE, SuccessModel, fit_success_model
from .transfer import TransferError, score_candidates, transfer_model
from .update import update_model
from .verify import BatchVerdict, Checker, Verdict

__all__ = [
    "Algorithm2",
    "DEFAULT_MAX_SEVERE_RISK",
    "fit_severity_model",
    "severe_risk",
    "Guided",
    "METHODS",
    "Plan",
    "Sampler",
    "sampler_for",
    "BatchVerdict",
    "Cause",
    "CheckResult",
    "Checker",
    "Correction",
    "Counterfactual",
    "DEFAULT_NOISE",
    "Diagnosis",
    "Evaluation",
    "ExecutionModel",
    "Explanation",
    "FORMATS",
    "Grounding",
    "LiteralExplanation",
    "MODEL_FORMAT",
    "MODEL_SCHEMA_VERSION",
    "ModelView",
    "Rejection",
    "Sample",
    "SampleResult",
    "SuccessModel",
    "Verdict",
    "diagnose",
    "explain",
    "export",
    "fit_success_model",
    "learn_model",
    "sample_parameters",
    "TransferError",
    "score_candidates",
    "transfer_model",
    "SparseSuccessModel",
    "update_model",
]
