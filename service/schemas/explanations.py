"""Response bodies mirroring the core's types (:mod:`execplain.rules.vocabulary`, :class:`execplain.reasoning.Explanation`,
:class:`execplain.reasoning.Diagnosis`): what ``to_json`` writes, field by field, so /openapi.json documents
every literal, margin and fix. A value is a JSON boolean for a boolean relation and the value's
name for an ordinal one."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, Field

__all__ = [
    "Value",
    "Violation",
    "ViolationAtom",
    "ConditionPublic",
    "Quantity",
    "LiteralExplanationPublic",
    "CounterfactualPublic",
    "ExplanationPublic",
    "CausePublic",
    "CorrectionPublic",
    "DiagnosisPublic",
]

Value = Annotated[bool | str, Field(description='true/false for a boolean relation, the value\'s name (e.g. "short") for an ordinal one')]


class Violation(BaseModel):
    """A precondition that does not hold (rules.vocabulary.Violation)."""

    relation: str
    expected: Value
    actual: Value


class ViolationAtom(Violation):
    """A violation with the atom clingo derived."""

    atom: str = Field(description="the checker's atom, e.g. violated(0,above,false)")


class ConditionPublic(BaseModel):
    """A literal relation = value (rules.vocabulary.Condition)."""

    relation: str
    value: Value


class Quantity(BaseModel):
    """The number behind a relation, in the relation's unit."""

    name: str = Field(description="the quantity, e.g. p_x - min(B_x)")
    value: float | None = Field(description="null where the quantity is not a finite number here (the literal is then violated)")
    unit: str


class LiteralExplanationPublic(BaseModel):
    """One precondition of the mode: required and observed value, quantity, margin, sentence."""

    relation: str
    expected: Value
    actual: Value = Field(description="the value in clingo's model of the grounded state")
    holds: bool
    quantity: Quantity
    margin: float = Field(description="signed distance of the quantity to the literal's region: positive inside (0 where not finite)")
    finite: bool = Field(True, description="false where the quantity is not a finite number here: the literal is violated")
    text: str


class CounterfactualPublic(BaseModel):
    """The smallest parameter change making every precondition hold, re-verified by clingo."""

    parameters: dict[str, float]
    verified: bool
    success_mean: float | None
    success_std: float | None
    changed: dict[str, float] = Field(description="parameter -> change")


class DriverPublic(BaseModel):
    """A parameter that moves F: its signed gradient per length scale (positive: increasing it raises F)."""

    parameter: str
    gradient_per_length_scale: float


class SuccessCheckPublic(BaseModel):
    """F's verdict beside R's (reasoning.SuccessCheck)."""

    mean: float
    std: float
    tau: float
    meets_tau: bool = Field(description="F's mean reaches tau: the guided sampler could return these parameters")
    drivers: list[DriverPublic] = Field(description="parameters by how much they move F, largest first")


class OutsideDataPublic(BaseModel):
    """A parameter outside the range the robot tried (reasoning.ranking.outside_data)."""

    parameter: str
    value: float
    low: float = Field(description="the lowest value among the experiences F learned from")
    high: float = Field(description="the highest value among the experiences F learned from")


class ExplanationPublic(BaseModel):
    """Why clingo accepts or rejects a parameterisation (reasoning.Explanation)."""

    accepted: bool
    mode: str
    mode_quantity: Quantity | None = Field(description="the quantity that selected the mode (constrained actions)")
    literals: list[LiteralExplanationPublic]
    violated: list[ViolationAtom]
    counterfactual: CounterfactualPublic | None
    counterfactual_note: str = Field(description="why there is no (verified) fix, when there is none")
    success_mean: float
    success_std: float
    success_check: SuccessCheckPublic | None
    f_doubts: bool = Field(description="R accepts but F's mean is below tau")
    outside_data: list[OutsideDataPublic] = Field(
        default_factory=list,
        description=(
            "parameters within their bounds but outside the range the robot tried: F's value there is "
            "extrapolated, and guided by default does not sample there"
        ),
    )
    refusals: list[str] = Field(
        default_factory=list,
        description="why the parameters are not accepted beyond R's literals: a parameter outside its bounds, a value "
        "that is not finite, a severe risk above max_severe_risk",
    )
    severe_risk: float | None = Field(
        None, description="the severity model S's predicted severe risk (null: the model has no S, or the parameters are out of the spec)"
    )
    max_severe_risk: float | None = Field(None, description="the bound severe_risk was judged against (null: none)")
    text: str


class CausePublic(BaseModel):
    """A candidate cause of a failure (reasoning.Cause)."""

    literals: list[ConditionPublic] = Field(description="what should have held")
    confidence: float
    parameter: str | None = Field(description="the parameter to change first (null: set by the context)")
    parameters: list[str]
    text: str


class CorrectionPublic(BaseModel):
    """Parameters moved away from the failure, accepted by clingo, with the highest F."""

    parameters: dict[str, float]
    success_mean: float
    success_std: float
    changed: dict[str, float]
    verified: bool
    severe_risk: float | None = Field(None, description="the severity model's predicted risk at the correction (null: no severity model)")


class DiagnosisPublic(BaseModel):
    """What went wrong in a failed execution (reasoning.Diagnosis)."""

    method: Literal["violation", "falsification"]
    mode: str
    diagnoses: list[CausePublic]
    correction: CorrectionPublic | None
    severe_risk: float | None = Field(
        None, description="the severity model's predicted risk at the executed parameters (null: no severity model, or out of the spec)"
    )
    refusals: list[str] = Field(
        default_factory=list, description="how the executed parameters lie outside the spec (bounds, non-finite values)"
    )
    text: str
    seconds: float = Field(description="time taken (reported only: the search is bounded by counts)")
