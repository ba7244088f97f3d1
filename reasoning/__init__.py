"""The execution model M = (R, F): GP success model, clingo verification, Algorithm 2 sampling,
explanations and diagnosis, JSON serialisation."""
from .model import MODEL_SCHEMA_VERSION, CheckResult, ExecutionModel, learn_model
from .sample import Sample, SampleResult, sample_parameters
from .sparse import SparseSuccessModel
from .success import SuccessModel, fit_success_model
from .update import update_model
from .verify import Checker, Verdict

__all__ = [
    "CheckResult", "Checker", "ExecutionModel", "MODEL_SCHEMA_VERSION", "Sample", "SampleResult", "SparseSuccessModel", "SuccessModel", "Verdict",
    "fit_success_model", "learn_model", "sample_parameters", "update_model",
]
