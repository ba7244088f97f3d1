"""The execution model M = (R, F) of paper Definition 2: learning (Alg. 1, lines 10-14), JSON I/O, checks.

``learn_model`` grounds the experiences (r(E), g(E)), learns R per mode by the entropy rule and
fits F; an :class:`ExecutionModel` verifies parameters with clingo, samples by Algorithm 2 and
round-trips through JSON (never pickle) with a schema version.
"""
from __future__ import annotations

import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from rules.counts import RelationCounts
from rules.asp import CHECKER_VERSION, json_value, model_facts, model_program
from rules.errors import InputError, LearningError, ModeNotLearnedError, ModelFormatError
from rules.experiences import parse_context, parse_experiences, parse_parameters
from rules.learn import DEFAULT_ENTROPY_THRESHOLD, Literal, ModePreconditions, RelationStatistics, learn_preconditions
from rules.relations import environment, features, ground, ground_mode, quantities
from rules.relations import mode_quantity as relations_mode_quantity
from rules.spec import ActionSpec, spec_from_dict
from rules.words import describe_preconditions

from .sparse import EXACT_MAX, SparseSuccessModel, fit_success, success_model_from_json
from .success import DEFAULT_NOISE, SuccessModel
from .verify import Checker, Verdict

if TYPE_CHECKING:
    from .repair import Repairer

__all__ = ["ExecutionModel", "Evaluation", "Grounding", "CheckResult", "learn_model", "MODEL_SCHEMA_VERSION"]

MODEL_SCHEMA_VERSION = 1
MODEL_FORMAT = "execplain.model"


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


@dataclass(frozen=True)
class CheckResult:
    """clingo's verdict for one (context, parameters)."""

    accepted: bool
    mode: str
    verdict: Verdict
    out_of_bounds: tuple[str, ...] = ()  # parameters outside the spec's bounds (not a precondition; the sampler never proposes them)

    def to_json(self) -> dict[str, Any]:
        return {
            "accepted": self.accepted,
            "mode": self.mode,
            "violated": [{"relation": r, "expected": json_value(e), "actual": json_value(a)} for r, e, a in self.verdict.violated],
            "out_of_bounds": list(self.out_of_bounds),
        }


class ExecutionModel:
    """M = (R, F) for one action (and optionally one object), with its clingo program."""

    def __init__(self, spec: ActionSpec, preconditions: Mapping[str, ModePreconditions], success_model: SuccessModel | SparseSuccessModel, *,
                 object_name: str | None = None, entropy_threshold: float = DEFAULT_ENTROPY_THRESHOLD,
                 train_modes: np.ndarray | None = None, metadata: Mapping[str, Any] | None = None,
                 relation_counts: RelationCounts | None = None) -> None:
        self.spec = spec
        n = success_model.X.shape[0]
        self.train_modes = np.zeros(n, dtype=np.int8) if train_modes is None else np.asarray(train_modes, dtype=np.int8)
        if self.train_modes.shape != (n,) or (self.train_modes < 0).any() or (self.train_modes >= len(spec.modes)).any():
            raise ModelFormatError("train_modes must give one valid mode index per training point", field="train_modes")
        self.preconditions = dict(preconditions)
        self.success_model = success_model
        self.object_name = object_name
        self.entropy_threshold = float(entropy_threshold)
        self.metadata = dict(metadata or {})
        # R's sufficient statistics (rules.counts); recovered exactly from the statistics when absent
        self.relation_counts = relation_counts or RelationCounts.from_preconditions(spec, self.preconditions)
        self._local = threading.local()

    # ---- the symbolic side ---------------------------------------------------------------
    @cached_property
    def program(self) -> str:
        """The ASP program (model facts + checker encoding) that clingo verifies against."""
        return model_program(self.spec, self.preconditions, object_name=self.object_name, entropy_threshold=self.entropy_threshold)

    def checker(self) -> Checker:
        """This thread's grounded clingo checker (clingo Controls are not shared between threads)."""
        checker = getattr(self._local, "checker", None)
        if checker is None:
            checker = self._local.checker = Checker(self.spec, self.program)
        return checker

    def repairer(self) -> "Repairer":
        """This thread's grounded clingo repair program (minimal repairs for diagnosis)."""
        from .repair import Repairer

        repairer = getattr(self._local, "repairer", None)
        if repairer is None:
            repairer = self._local.repairer = Repairer(self.spec, model_facts(self.spec, self.preconditions, object_name=self.object_name,
                                                                                  entropy_threshold=self.entropy_threshold))
        return repairer

    def describe(self) -> str:
        """The learned preconditions per mode in words."""
        return describe_preconditions(self.spec, self.preconditions, self.object_name)

    def literals(self, mode: str) -> tuple[Literal, ...]:
        return self.preconditions[mode].preconditions

    # ---- grounding and checking --------------------------------------------------------------
    def ground(self, context: Mapping[str, np.ndarray], parameters: np.ndarray) -> Grounding:
        """Ground one parsed context (:func:`rules.experiences.parse_context`) with parameter rows (n, p)."""
        params = np.atleast_2d(np.asarray(parameters, dtype=float))
        env = environment(self.spec, context, params)
        q = quantities(self.spec, env)
        mode = int(ground_mode(self.spec, env)[0])
        mq = relations_mode_quantity(self.spec, env)
        return Grounding(env, q, ground(self.spec, env, q), mode, features(self.spec, env), None if mq is None else float(mq[0]))

    def require_learned(self, mode: int) -> str:
        name = self.spec.modes[mode]
        mp = self.preconditions.get(name)
        if mp is None or not mp.learned:
            raise ModeNotLearnedError(f"the context is in mode {name!r} of action {self.spec.name!r}, for which no successful experience was seen", field="context")
        return name

    def evaluate(self, context: Mapping[str, Any], parameters: Mapping[str, Any]) -> Evaluation:
        """Parse and ground one (context, parameters) and verify it by clingo (check, explain, diagnose)."""
        ctx = parse_context(self.spec, context)
        vector = parse_parameters(self.spec, parameters)
        g = self.ground(ctx, vector[None, :])
        name = self.require_learned(g.mode)
        return Evaluation(ctx, vector, g, name, self.checker().check_one(g.states[0], g.mode))

    def check(self, context: Mapping[str, Any], parameters: Mapping[str, Any]) -> CheckResult:
        """Verify one parameterisation in one context by clingo."""
        ev = self.evaluate(context, parameters)
        outside = tuple(p.name for p, v in zip(self.spec.parameters, ev.vector.tolist()) if not p.low <= v <= p.high)
        return CheckResult(ev.verdict.accepted, ev.mode, ev.verdict, outside)

    def predict(self, context: Mapping[str, Any], parameters: Sequence[Mapping[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
        """F's mean and std for parameter sets in one context."""
        if not parameters:
            raise InputError("expected at least one parameter set", field="parameters")
        ctx = parse_context(self.spec, context)
        rows = np.stack([parse_parameters(self.spec, p, f"parameters[{i}]") for i, p in enumerate(parameters)])
        g = self.ground(ctx, rows)
        return self.success_model.predict(g.features)

    def sample(self, context: Mapping[str, Any], count: int = 1, **kwargs: Any) -> list[Any]:
        """Samples (default method ``guided``); see :func:`reasoning.sample.sample_parameters` for the options."""
        from .sample import sample_parameters

        return sample_parameters(self, context, count=count, **kwargs).samples

    def explain(self, context: Mapping[str, Any], parameters: Mapping[str, Any]) -> Any:
        """Why clingo accepts or rejects these parameters; see :func:`reasoning.explain.explain`."""
        from .explain import explain

        return explain(self, context, parameters)

    def diagnose(self, context: Mapping[str, Any], parameters: Mapping[str, Any], **kwargs: Any) -> Any:
        """Diagnose a failed execution; see :func:`reasoning.diagnose.diagnose`."""
        from .diagnose import diagnose

        return diagnose(self, context, parameters, **kwargs)

    # ---- JSON ----------------------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        modes = {}
        for mode in self.spec.modes:
            mp = self.preconditions.get(mode) or ModePreconditions(mode, 0, 0, (), ())
            modes[mode] = {
                "learned": mp.learned,
                "n_experiences": mp.n_experiences,
                "n_successes": mp.n_successes,
                "preconditions": [
                    {"relation": l.relation, "value": l.value, "probability": l.probability, "entropy": l.entropy, "support": l.support}
                    for l in mp.preconditions
                ],
                "statistics": [{"relation": s.relation, "distribution": s.distribution, "entropy": s.entropy} for s in mp.statistics],
            }
        return {
            "format": MODEL_FORMAT,
            "schema_version": MODEL_SCHEMA_VERSION,
            "checker_version": CHECKER_VERSION,
            "action": self.spec.name,
            "object": self.object_name,
            "entropy_threshold": self.entropy_threshold,
            "n_experiences": int(self.success_model.n_train),
            "feature_names": list(self.spec.feature_names),
            "modes": modes,
            "success_model": self.success_model.to_json(),
            "train_modes": self.train_modes.tolist(),
            "relation_counts": self.relation_counts.to_json(self.spec),
            "metadata": self.metadata,
            "spec": self.spec.to_dict(),
        }

    @classmethod
    def from_json(cls, doc: Mapping[str, Any]) -> "ExecutionModel":
        """Rebuild a model exactly as saved (no refitting); raises ModelFormatError on bad documents."""
        if not isinstance(doc, Mapping) or doc.get("format") != MODEL_FORMAT:
            raise ModelFormatError(f"not an execplain model (format must be {MODEL_FORMAT!r})", field="format")
        if doc.get("schema_version") != MODEL_SCHEMA_VERSION:
            raise ModelFormatError(f"unsupported schema_version {doc.get('schema_version')!r}; this execplain reads {MODEL_SCHEMA_VERSION}", field="schema_version")
        try:
            spec = spec_from_dict(doc["spec"])
            pre: dict[str, ModePreconditions] = {}
            for mode in spec.modes:
                m = doc["modes"][mode]
                lits = tuple(Literal(p["relation"], p["value"], float(p["probability"]), float(p["entropy"]), int(p.get("support", 0))) for p in m["preconditions"])
                for lit in lits:
                    spec.relations[spec.relation_index(lit.relation)].code_of(lit.value)
                stats = tuple(RelationStatistics(s["relation"], dict(s["distribution"]), float(s["entropy"])) for s in m.get("statistics", []))
                pre[mode] = ModePreconditions(mode, int(m["n_experiences"]), int(m["n_successes"]), lits, stats)
            success = success_model_from_json(doc["success_model"])
            counts = RelationCounts.from_json(spec, doc["relation_counts"]) if doc.get("relation_counts") is not None else None
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFormatError(f"invalid model document: missing or bad {exc}") from None
        if success.X.shape[1] != len(spec.features):
            raise ModelFormatError("success_model dimension does not match the spec's features", field="success_model.X")
        if counts is not None:  # the counts must give the saved preconditions (else updates would drift from them)
            try:
                again = counts.preconditions(spec, float(doc.get("entropy_threshold", DEFAULT_ENTROPY_THRESHOLD)))
            except LearningError as exc:
                raise ModelFormatError(f"relation_counts are not learnable: {exc}", field="relation_counts") from None
            if any(again[m].preconditions != pre[m].preconditions for m in spec.modes):
                raise ModelFormatError("relation_counts do not give the saved preconditions (corrupted data?)", field="relation_counts")
        try:
            train_modes = np.asarray(doc["train_modes"], dtype=np.int64)
        except (KeyError, TypeError, ValueError):
            raise ModelFormatError("missing or bad train_modes", field="train_modes") from None
        return cls(spec, pre, success, object_name=doc.get("object"), entropy_threshold=float(doc.get("entropy_threshold", DEFAULT_ENTROPY_THRESHOLD)),
                   train_modes=train_modes, metadata=doc.get("metadata") or {}, relation_counts=counts)


def learn_model(spec: ActionSpec, experiences: Sequence[Mapping[str, Any]], object_name: str | None = None, *,
                entropy_threshold: float = DEFAULT_ENTROPY_THRESHOLD, noise: float | None = DEFAULT_NOISE, ard: bool = True,
                random_state: int = 0, metadata: Mapping[str, Any] | None = None, max_exact: int = EXACT_MAX) -> ExecutionModel:
    """Algorithm 1, lines 10-14: S = r(E), R = extractPreconditions(S+), X = g(E), F = GP(X, y).

    ``noise`` None (the default) learns F's noise term from the data; a number fixes it.
    ``random_state`` seeds the GP optimiser's restarts (same inputs, same model). F is the exact
    GP up to ``max_exact`` experiences and a sparse GP (reasoning.sparse) above; R comes from
    per-mode counts (rules.counts), kept in the model for incremental updates."""
    data = parse_experiences(spec, experiences, object_name=object_name)
    if len(data) == 0 and object_name is not None and len(experiences):
        raise LearningError(f"none of the {len(experiences)} experiences of action {spec.name!r} is of object {object_name!r}", field="object")
    env = environment(spec, data.context, data.parameters)
    states = ground(spec, env)
    modes = ground_mode(spec, env)
    pre = learn_preconditions(spec, states, modes, data.success, entropy_threshold)
    counts = RelationCounts.of(spec, states, modes, data.success)
    X = features(spec, env)
    success, centres = fit_success(X, data.success.astype(float), noise=noise, ard=ard, random_state=random_state, max_exact=max_exact)
    return ExecutionModel(spec, pre, success, object_name=object_name, entropy_threshold=entropy_threshold, train_modes=modes[centres],
                          metadata=metadata, relation_counts=counts)
