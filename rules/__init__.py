"""The symbolic side of execplain: action specs, relation grounding (eq. 8-10), the entropy
precondition learner (eq. 1-3) and emission of learned preconditions as ASP (and PDDL)."""
from .errors import (ExecplainError, ExperienceError, InputError, LearningError, ModelFormatError, ModeNotLearnedError,
                     SamplingError, SpecError, UnknownActionError)
from .learn import DEFAULT_ENTROPY_THRESHOLD, Literal, ModePreconditions, learn_preconditions
from .spec import ActionSpec, list_actions, load_action, spec_from_dict

__all__ = [
    "ActionSpec", "DEFAULT_ENTROPY_THRESHOLD", "ExecplainError", "ExperienceError", "InputError", "LearningError", "Literal",
    "ModePreconditions", "ModeNotLearnedError", "ModelFormatError", "SamplingError", "SpecError", "UnknownActionError",
    "learn_preconditions", "list_actions", "load_action", "spec_from_dict",
]
