"""What the verbs (sample, explain, diagnose, export) need of a model: one context grounded with
parameter rows, and the model's interface as a Protocol, so that the verb modules never import
:mod:`execplain.reasoning.model` and :mod:`execplain.reasoning.model` can import them (no import cycle)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from execplain.rules.learn import Literal, ModePreconditions
from execplain.rules.spec import ActionSpec
from execplain.rules.vocabulary import Verdict

from .repair import Repairer
from .sparse import SparseSuccessModel
from .success import SuccessModel
from .verify import Checker

if TYPE_CHECKING:
    from .plan import Plan

__all__ = ["Grounding", "Evaluation", "ModelView"]


@dataclass(frozen=True)
class Grounding:
    """One context with n parameter vectors, grounded: env, quantities (n, k), states (n, k), mode."""

    env: dict[str, np.ndarray]
    quantities: np.ndarray
    states: np.ndarray
    mode: int
    features: np.ndarray
    mode_quantity: float | None


@dataclass(frozen=True)
class Evaluation:
    """One (context, parameters) parsed, grounded and verified by clingo."""

    context: dict[str, np.ndarray]
    vector: np.ndarray
    grounding: Grounding
    mode: str
    verdict: Verdict


class ModelView(Protocol):
    """An execution model M = (R, F) as the verbs use it (:class:`execplain.reasoning.model.ExecutionModel`)."""

    spec: ActionSpec
    preconditions: dict[str, ModePreconditions]
    success_model: SuccessModel | SparseSuccessModel
    severity_model: SuccessModel | SparseSuccessModel | None
    train_modes: np.ndarray
    object_name: str | None

    @property
    def program(self) -> str: ...

    @property
    def plan(self) -> "Plan": ...

    def checker(self) -> Checker: ...

    def repairer(self) -> Repairer: ...

    def describe(self) -> str: ...

    def literals(self, mode: str) -> tuple[Literal, ...]: ...

    def require_learned(self, mode: int) -> str: ...

    def ground(self, context: Mapping[str, np.ndarray], parameters: np.ndarray) -> Grounding: ...

    def evaluate(self, context: Mapping[str, Any], parameters: Mapping[str, Any]) -> Evaluation: ...
