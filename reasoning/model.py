"""The execution model M = (R, F, S): paper Definition 2's (R, F) and a severity model S;
learning (Alg. 1, lines 10-14) and the model.

``learn_model`` grounds the experiences (r(E), g(E)), learns R per mode by the entropy rule,
fits F and, where some experience failed severely, S (:mod:`execplain.reasoning.severity`). An :class:`ExecutionModel` is data (spec, R, F) plus its ASP program and a per-thread
clingo checker; the verbs (:func:`execplain.reasoning.sample_parameters`, :func:`execplain.reasoning.explain`,
:func:`execplain.reasoning.diagnose`, :func:`execplain.reasoning.export`) are functions over it, with thin methods
of the same names; its JSON document and files are :mod:`execplain.reasoning.documents`'s (never pickle).
"""

from __future__ import annotations

import json
import threading
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from execplain.rules.asp import CHECKER_VERSION, model_facts, model_program
from execplain.rules.counts import RelationCounts
from execplain.rules.errors import InputError, LearningError, ModelFormatError, ModeNotLearnedError
from execplain.rules.experiences import parse_context, parse_experiences, parse_parameters
from execplain.rules.learn import DEFAULT_ENTROPY_THRESHOLD, Literal, ModePreconditions, learn_preconditions
from execplain.rules.names import check_name
from execplain.rules.relations import environment, features, ground, ground_mode, quantities
from execplain.rules.relations import mode_quantity as relations_mode_quantity
from execplain.rules.spec import ActionSpec, spec_from_dict
from execplain.rules.vocabulary import Verdict
from execplain.rules.words import describe_preconditions

from . import documents
from .admissible import bounds_reasons, finite_predict, nonfinite_reason
from .diagnose import Diagnosis, diagnose
from .documents import MODEL_FORMAT, MODEL_SCHEMA_VERSION
from .explain import Explanation, explain
from .export import export
from .features import feature_table
from .grounding import Evaluation, Grounding
from .plan import Plan
from .repair import Repairer
from .sample import Sample, sample_parameters
from .samplers import Sampler, sampler_for
from .severity import fit_severity_model, severe_risk
from .sparse import EXACT_MAX, SparseSuccessModel, fit_success, success_model_from_json
from .success import DEFAULT_NOISE, PAPER_F, SuccessModel, fit_paper_success_model
from .verify import Checker

_EDGE_SPELLINGS = ("method", "tau", "verify", "robust_step", "within_data", "group_size", "max_severe_risk")

__all__ = ["ExecutionModel", "Assessment", "Evaluation", "Grounding", "CheckResult", "learn_model", "MODEL_SCHEMA_VERSION", "MODEL_FORMAT"]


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
            "violated": [v.to_json() for v in self.verdict.violated],
            "out_of_bounds": list(self.out_of_bounds),
        }


@dataclass(frozen=True)
class Assessment:
    """F and S at parameter sets of one context: F's mean and std (m,) (F's prior where not
    finite), S's severe risk (m,) (None: no S), and per set the reasons it is inadmissible
    (outside its bounds, not finite; empty: admissible)."""

    mean: np.ndarray
    std: np.ndarray
    severe_risk: np.ndarray | None
    reasons: tuple[tuple[str, ...], ...]

    @property
    def admissible(self) -> list[bool]:
        return [not r for r in self.reasons]


class ExecutionModel:
    """M = (R, F, S) for one action (and optionally one object), with its clingo program; S, the
    severity model, is None for a model that never saw a severe failure (and in older documents)."""

    def __init__(
        self,
        spec: ActionSpec,
        preconditions: Mapping[str, ModePreconditions],
        success_model: SuccessModel | SparseSuccessModel,
        *,
        object_name: str | None = None,
        entropy_threshold: float = DEFAULT_ENTROPY_THRESHOLD,
        train_modes: np.ndarray | None = None,
        metadata: Mapping[str, Any] | None = None,
        relation_counts: RelationCounts | None = None,
        severity_model: SuccessModel | SparseSuccessModel | None = None,
    ) -> None:
        self.spec = spec
        n = success_model.X.shape[0]
        self.train_modes = np.zeros(n, dtype=spec.code_dtype) if train_modes is None else np.asarray(train_modes, dtype=spec.code_dtype)
        if self.train_modes.shape != (n,) or (self.train_modes < 0).any() or (self.train_modes >= len(spec.modes)).any():
            raise ModelFormatError("train_modes must give one valid mode index per training point", field="train_modes")
        self.preconditions = dict(preconditions)
        self.success_model = success_model
        if severity_model is not None and severity_model.X.shape[1] != success_model.X.shape[1]:
            raise ModelFormatError("severity_model dimension does not match the success model's features", field="severity_model.X")
        self.severity_model = severity_model
        self.object_name = None if object_name is None else check_name(object_name, "object")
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

    @cached_property
    def plan(self) -> Plan:
        """What sampling needs of this model that does not depend on the context, built on first use."""
        return Plan(self)

    def checker(self) -> Checker:
        """This thread's grounded clingo checker (clingo Controls are not shared between threads)."""
        checker = getattr(self._local, "checker", None)
        if checker is None:
            checker = self._local.checker = Checker(self.spec, self.program)
        return checker

    def repairer(self) -> Repairer:
        """This thread's grounded clingo repair program (minimal repairs for diagnosis)."""
        repairer = getattr(self._local, "repairer", None)
        if repairer is None:
            repairer = self._local.repairer = Repairer(
                self.spec,
                model_facts(self.spec, self.preconditions, object_name=self.object_name, entropy_threshold=self.entropy_threshold),
            )
        return repairer

    def describe(self) -> str:
        """The learned preconditions per mode in words."""
        return describe_preconditions(self.spec, self.preconditions, self.object_name)

    def literals(self, mode: str) -> tuple[Literal, ...]:
        return self.preconditions[mode].preconditions

    # ---- grounding and checking --------------------------------------------------------------
    def ground(self, context: Mapping[str, np.ndarray], parameters: np.ndarray) -> Grounding:
        """Ground one parsed context (:func:`execplain.rules.experiences.parse_context`) with parameter rows (n, p)."""
        params = np.atleast_2d(np.asarray(parameters, dtype=float))
        with np.errstate(all="ignore"):  # a user's expression may be undefined here: the verbs read non-finite values as reasons
            env = environment(self.spec, context, params)
            q = quantities(self.spec, env)
            mode = int(ground_mode(self.spec, env)[0])
            mq = relations_mode_quantity(self.spec, env)
            return Grounding(env, q, ground(self.spec, env, q), mode, features(self.spec, env), None if mq is None else float(mq[0]))

    def require_learned(self, mode: int) -> str:
        name = self.spec.modes[mode]
        mp = self.preconditions.get(name)
        if mp is None or not mp.learned:
            raise ModeNotLearnedError(
                f"the context is in mode {name!r} of action {self.spec.name!r}, for which no successful experience was seen",
                field="context",
            )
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
        finite = bool(np.isfinite(ev.grounding.quantities).all())  # a non-finite quantity satisfies no literal
        return CheckResult(ev.verdict.accepted and not outside and finite, ev.mode, ev.verdict, outside)

    def predict(self, context: Mapping[str, Any], parameters: Sequence[Mapping[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
        """F's mean and std for parameter sets in one context (F's prior where its value is not finite)."""
        a = self.assess(context, parameters)
        return a.mean, a.std

    def assess(self, context: Mapping[str, Any], parameters: Sequence[Mapping[str, Any]]) -> Assessment:
        """F's mean and std, S's severe risk and whether each parameter set is admissible (within
        its bounds, finite features and F), with the reasons where not (:class:`Assessment`)."""
        if not parameters:
            raise InputError("expected at least one parameter set", field="parameters")
        ctx = parse_context(self.spec, context)
        rows = np.stack([parse_parameters(self.spec, p, f"parameters[{i}]") for i, p in enumerate(parameters)])
        with np.errstate(all="ignore"):  # non-finite values become reasons below
            g = self.ground(ctx, rows)
        mean, std, fine = finite_predict(self.success_model, g.features)
        reasons = [
            bounds_reasons(self.spec, row) + ([] if ok else [nonfinite_reason(self.spec, x)]) for row, x, ok in zip(rows, g.features, fine)
        ]
        risk = None
        if self.severity_model is not None:
            risk = severe_risk(self.severity_model, g.features)
        return Assessment(mean, std, risk, tuple(tuple(r) for r in reasons))

    # ---- the verbs, as methods (see the functions for the options) ----------------------------
    def sample(self, context: Mapping[str, Any], sampler: Sampler | None = None, count: int = 1, **kwargs: Any) -> list[Sample]:
        """Accepted samples by ``sampler`` (default :class:`execplain.reasoning.Guided`); :func:`execplain.reasoning.sample_parameters`
        also gives the rejections. Deprecated: the edge spellings ``method``, ``tau``, ``verify``,
        ``robust_step``, ``within_data`` as keywords (mapped by :func:`execplain.reasoning.sampler_for`)."""
        legacy = {k: kwargs.pop(k) for k in _EDGE_SPELLINGS if k in kwargs}
        if legacy:
            if sampler is not None:
                raise InputError(f"give either a sampler or {', '.join(sorted(legacy))}, not both", field=sorted(legacy)[0])
            warnings.warn(
                "ExecutionModel.sample(method=..., tau=..., ...) is deprecated; pass a sampler "
                "(execplain.reasoning.Guided, execplain.reasoning.Algorithm2 or execplain.reasoning.sampler_for(...))",
                DeprecationWarning,
                stacklevel=2,
            )
            sampler = sampler_for(legacy.pop("method", None), **legacy)
        return sample_parameters(self, context, sampler, count=count, **kwargs).samples

    def explain(self, context: Mapping[str, Any], parameters: Mapping[str, Any], **kwargs: Any) -> Explanation:
        """Why clingo accepts or rejects these parameters; see :func:`execplain.reasoning.explain`."""
        return explain(self, context, parameters, **kwargs)

    def diagnose(self, context: Mapping[str, Any], parameters: Mapping[str, Any], **kwargs: Any) -> Diagnosis:
        """Diagnose a failed execution; see :func:`execplain.reasoning.diagnose`."""
        return diagnose(self, context, parameters, **kwargs)

    def export(self, fmt: str) -> str:
        """The learned rules as ``asp``, ``pddl`` or ``text``; see :func:`execplain.reasoning.export`."""
        return export(self, fmt)

    # ---- JSON ----------------------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        """The model document (:mod:`execplain.reasoning.documents`)."""
        return {
            "format": MODEL_FORMAT,
            "schema_version": MODEL_SCHEMA_VERSION,
            "checker_version": CHECKER_VERSION,
            "action": self.spec.name,
            "object": self.object_name,
            "entropy_threshold": self.entropy_threshold,
            "n_experiences": int(self.success_model.n_train),
            "feature_names": list(self.spec.feature_names),
            "modes": documents.preconditions_to_json(self.spec, self.preconditions),
            "success_model": {**self.success_model.to_json(), "features": feature_table(self.spec)},
            # S only where there is one: a model without severe failures writes the same document as before S existed
            **({} if self.severity_model is None else {"severity_model": self.severity_model.to_json()}),
            "train_modes": self.train_modes.tolist(),
            "relation_counts": self.relation_counts.to_json(self.spec),
            "metadata": self.metadata,
            "spec": self.spec.to_dict(),
        }

    @classmethod
    def from_json(cls, doc: Mapping[str, Any]) -> ExecutionModel:
        """Rebuild a model exactly as saved (no refitting); raises ModelFormatError on bad documents."""
        documents.check_header(doc)
        try:
            spec = spec_from_dict(doc["spec"])
            pre = documents.preconditions_from_json(spec, doc["modes"])
            success = success_model_from_json(doc["success_model"])
            counts = RelationCounts.from_json(spec, doc["relation_counts"]) if doc.get("relation_counts") is not None else None
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFormatError(f"invalid model document: missing or bad {exc}") from None
        severity = None
        if doc.get("severity_model") is not None:  # absent: a model without severe failures, or a document from before S
            try:
                severity = success_model_from_json(doc["severity_model"])
            except ModelFormatError as exc:
                raise ModelFormatError(exc.message.replace("success_model", "severity_model"), field="severity_model") from None
            if severity.X.shape[1] != len(spec.features):
                raise ModelFormatError("severity_model dimension does not match the spec's features", field="severity_model.X")
        if success.X.shape[1] != len(spec.features):
            raise ModelFormatError("success_model dimension does not match the spec's features", field="success_model.X")
        listed = doc["success_model"].get("features")  # absent in documents written before F listed its features
        if listed is not None and listed != feature_table(spec):
            raise ModelFormatError(
                "success_model.features differ from the spec's features (name, expr, unit)", field="success_model.features"
            )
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
        if doc.get("object") is not None:
            check_name(doc["object"], "object", error=ModelFormatError)
        return cls(
            spec,
            pre,
            success,
            object_name=doc.get("object"),
            entropy_threshold=float(doc.get("entropy_threshold", DEFAULT_ENTROPY_THRESHOLD)),
            train_modes=train_modes,
            metadata=doc.get("metadata") or {},
            relation_counts=counts,
            severity_model=severity,
        )

    @classmethod
    def load(cls, path: str | Path) -> ExecutionModel:
        """Read a MODEL.json file; bad JSON or a bad document raises ModelFormatError."""
        return cls.from_json(documents.read_document(path))

    def save(self, path: str | Path) -> None:
        """Write the model document to ``path`` (deterministic JSON)."""
        documents.write_document(path, self.to_json())


def learn_model(
    spec: ActionSpec,
    experiences: Sequence[Mapping[str, Any]],
    object_name: str | None = None,
    *,
    entropy_threshold: float = DEFAULT_ENTROPY_THRESHOLD,
    noise: float | None = DEFAULT_NOISE,
    ard: bool = True,
    metadata: Mapping[str, Any] | None = None,
    random_state: int = 0,
    max_exact: int = EXACT_MAX,
    paper_gp: bool = False,
) -> ExecutionModel:
    """Algorithm 1, lines 10-14: S = r(E), R = extractPreconditions(S+), X = g(E), F = GP(X, y).

    ``paper_gp`` fits the authors' F instead of execplain's (:func:`execplain.reasoning.success.fit_paper_success_model`:
    their kernel, bounds and alpha, one length scale; always exact), for running the published
    Algorithm 2 as published; the model's ``metadata["success_model"]`` says which F it holds.
    ``noise`` None (the default) learns F's noise term from the data; a number fixes it.
    ``random_state`` seeds the GP optimiser's restarts: the same experiences and seed give the
    same model. F is the exact GP up to ``max_exact`` experiences and a sparse GP
    (reasoning.sparse) above; R comes from per-mode counts (rules.counts), kept in the model for
    incremental updates. S is fitted to the severe labels where some experience has one (the
    same features X; None otherwise).
    """
    if isinstance(random_state, bool) or not isinstance(random_state, int) or not 0 <= random_state < 2**32:
        raise InputError(f"random_state must be an integer in [0, 2**32), got {random_state!r}", field="random_state")
    data = parse_experiences(spec, experiences, object_name=object_name)
    if len(data) == 0 and object_name is not None and len(experiences):
        raise LearningError(
            f"none of the {len(experiences)} experiences of action {spec.name!r} is of object {object_name!r}", field="object"
        )
    with np.errstate(all="ignore"):  # a user's relation undefined at an experience reads as false (no comparison holds)
        env = environment(spec, data.context, data.parameters)
        states = ground(spec, env)
        modes = ground_mode(spec, env)
    pre = learn_preconditions(spec, states, modes, data.success, entropy_threshold)
    counts = RelationCounts.of(spec, states, modes, data.success)
    X = features(spec, env)
    _check_features(spec, X)
    if not isinstance(paper_gp, bool):
        raise InputError(f"paper_gp must be true or false, got {paper_gp!r}", field="paper_gp")
    if paper_gp:
        if noise is not None or not ard:
            raise InputError("the paper's F has its own alpha and one length scale: leave noise and ard unset", field="paper_gp")
        success: SuccessModel | SparseSuccessModel = fit_paper_success_model(X, data.success.astype(float))
        centres = np.arange(len(data))
    else:
        success, centres = fit_success(X, data.success.astype(float), noise=noise, ard=ard, random_state=random_state, max_exact=max_exact)
    severity = fit_severity_model(X, np.asarray([s == "severe" for s in data.severity]), random_state=random_state, max_exact=max_exact)
    meta = {**dict(metadata or {}), "success_model": {"fit": "paper", **PAPER_F} if paper_gp else {"fit": "execplain"}}
    model = ExecutionModel(
        spec,
        pre,
        success,
        object_name=object_name,
        entropy_threshold=entropy_threshold,
        train_modes=modes[centres],
        metadata=meta,
        relation_counts=counts,
        severity_model=severity,
    )
    check_usable(model, noise_fixed=noise is not None or paper_gp)
    return model


def _check_features(spec: ActionSpec, X: np.ndarray) -> None:
    """F's inputs g(E) are finite (a feature expression such as 1 / dx can give infinity or NaN
    where the experiences themselves are finite); LearningError naming the first that is not."""
    bad = ~np.isfinite(X)
    if bad.any():
        i, j = (int(v) for v in np.argwhere(bad)[0])
        f = spec.features[j]
        raise LearningError(
            f"F cannot be fit: feature {f.name!r}{f' = {f.expr.source}' if f.expr is not None else ''} is {X[i, j]!r} "
            f"for experience {i} (of the {X.shape[0]} learned from)",
            field=f"experiences[{i}]",
        )


def check_usable(model: ExecutionModel, *, noise_fixed: bool = False) -> None:
    """A just-learned model passes what reading it back will check, so that no model is stored that
    cannot be used: its document is finite throughout (JSON holds no NaN or infinity) and
    ``ExecutionModel.from_json`` accepts it (F's predictions reproduce, the relation counts give
    R). Otherwise InputError (a 422 over REST): naming ``noise`` when a fixed noise was given (the
    one setting that can make F unusable on finite data), else naming the experiences."""

    try:
        doc = json.loads(json.dumps(model.to_json(), allow_nan=False))
        ExecutionModel.from_json(doc)
    except (ValueError, ModelFormatError, np.linalg.LinAlgError) as exc:
        what = exc.message if isinstance(exc, ModelFormatError) else "its fitted state is not finite (NaN or infinity)"
        message = f"the learned model would not be usable: {what}"
        raise InputError(message, field="noise" if noise_fixed else "experiences") from None
