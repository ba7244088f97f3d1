"""The symbolic side of execplain: action specs, relation grounding (eq. 8-10), the entropy
precondition learner (eq. 1-3) and emission of learned preconditions as ASP (and PDDL).

The names below load with their module on first use, so ``import execplain.rules.errors`` (the
REST client's errors) loads neither numpy nor clingo.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

_EXPORTS = {
    "execplain.rules.errors": (
        "ExecplainError",
        "ExperienceError",
        "InputError",
        "LearningError",
        "ModelFormatError",
        "ModeNotLearnedError",
        "SamplingError",
        "SpecError",
        "UnknownActionError",
    ),
    "execplain.rules.experiences": ("read_experiences",),
    "execplain.rules.learn": (
        "DEFAULT_ENTROPY_THRESHOLD",
        "Literal",
        "ModePreconditions",
        "learn_preconditions",
    ),
    "execplain.rules.spec": (
        "ActionSpec",
        "list_actions",
        "load_action",
        "spec_from_dict",
    ),
    "execplain.rules.vocabulary": (
        "Condition",
        "Value",
        "Verdict",
        "Violation",
    ),
}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}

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

if TYPE_CHECKING:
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


def __getattr__(name: str) -> Any:
    if name not in _MODULE_OF:
        raise AttributeError(f"module 'execplain.rules' has no attribute {name!r}")
    value = getattr(importlib.import_module(_MODULE_OF[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
