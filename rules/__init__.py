"""The symbolic side of execplain: action specs, relation grounding (eq. 8-10), the entropy
precondition learner (eq. 1-3) and emission of learned preconditions as ASP (and PDDL)."""

from .errors import (
    ExecplainError,
    ExperienceError,
    InputError,
    LearningError,
    ModelFormatError,
    ModeNotLearnedError,
    SamplingError,
    SpecError,
    UnknownActionError,
)
from .experiences import read_experiences
from .learn import DEFAULT_ENTROPY_THRESHOLD, Literal, ModePreconditions, learn_preconditions
from .spec import ActionSpec, list_actions, load_action, spec_from_dict
from .vocabulary import Condition, Value, Verdict, Violation

__all__ = [
    "ActionSpec",
    "Condition",
    "DEFAULT_ENTROPY_THRESHOLD",
    "ExecplainError",
    "ExperienceError",
    "InputError",
    "LearningError",
    "Literal",
    "ModePreconditions",
    "ModeNotLearnedError",
    "ModelFormatError",
    "SamplingError",
    "SpecError",
    "UnknownActionError",
    "Value",
    "Verdict",
    "Violation",
    "learn_preconditions",
    "list_actions",
    "load_action",
    "read_experiences",
    "spec_from_dict",
]
