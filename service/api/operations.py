"""What the routes do, between the HTTP layer and the core: validation against specs, learning
and sampling with storage. Blocking (called from FastAPI's threadpool); no HTTP types here."""
from __future__ import annotations

import re
import secrets
from collections.abc import Mapping, Sequence
from typing import Any

from rules.asp import json_value
from rules.errors import ExperienceError, InputError

from ..store import crud
from ..store.tables import ModelRow, SampleRow
from .deps import Services
from .errors import Conflict, NotFound

__all__ = ["validate_experiences", "store_experiences", "learn", "model_entry", "draw", "sample_response", "sample", "why", "model_public",
           "action_public", "register_action"]

_INDEX = re.compile(r"^experiences\[(\d+)\]")


def action_public(spec: Any, origin: str) -> dict[str, Any]:
    return {"name": spec.name, "kind": spec.kind, "description": spec.description, "origin": origin,
            "parameters": list(spec.parameter_names), "context": {c.name: c.size for c in spec.context},
            "modes": list(spec.modes), "spec": spec.to_dict()}


def register_action(services: Services, doc: Mapping[str, Any]) -> dict[str, Any]:
    from rules.spec import spec_from_dict

    spec = spec_from_dict(doc)
    if services.specs.shipped(spec.name) is not None:
        raise Conflict(f"action {spec.name!r} is shipped with execplain and cannot be redefined", field="name")
    from sqlalchemy.exc import IntegrityError

    try:
        with services.db.write() as session:
            if crud.get_action(session, spec.name) is not None:
                raise Conflict(f"action {spec.name!r} is already registered", field="name")
            crud.add_action(session, spec.name, spec.to_dict())
    except IntegrityError:
        raise Conflict(f"action {spec.name!r} is already registered", field="name") from None
    return action_public(spec, "registered")


def validate_experiences(services: Services, records: Sequence[Mapping[str, Any]]) -> None:
    """Check every record against its action's spec; the error names experiences[i]...."""
    from rules.experiences import parse_experiences

    groups: dict[str, list[int]] = {}
    for i, rec in enumerate(records):
        groups.setdefault(rec["action"], []).append(i)
    for action, idx in groups.items():
        spec = services.specs.get(action, field=f"experiences[{idx[0]}].action")
        try:
            parse_experiences(spec, [records[i] for i in idx])
        except ExperienceError as exc:
            field = exc.field
            m = _INDEX.match(field or "")
            if m:
                field = f"experiences[{idx[int(m.group(1))]}]" + field[m.end():]  # type: ignore[index]
            raise ExperienceError(exc.message, field=field) from None


def store_experiences(services: Services, records: Sequence[Mapping[str, Any]]) -> list[int]:
    from ..store.transfer import record_outcomes

    validate_experiences(services, records)
    with services.db.write() as session:
        ids = crud.add_experiences(session, records)
        record_outcomes(session, records)  # outcomes of transferred models update their Beta counts
        return ids


def model_public(row: ModelRow, with_ids: bool = False) -> dict[str, Any]:
    doc = row.document
    modes = {name: {k: m.get(k) for k in ("learned", "n_experiences", "n_successes", "preconditions")} for name, m in doc["modes"].items()}
    return {"id": row.id, "action": row.action, "object": row.object, "version": row.version, "n_experiences": row.n_experiences,
            "entropy_threshold": row.entropy_threshold, "modes": modes, "created_at": row.created_at,
            "experience_ids": list(row.experience_ids) if with_ids else None, "metadata": doc.get("metadata") or {}}


def learn(services: Services, action: str, object_name: str | None, entropy_threshold: float) -> ModelRow:
    """Learn a new model version from every stored experience of (action, object)."""
    from reasoning.model import learn_model
    from rules.errors import LearningError

    spec = services.specs.get(action)
    with services.db.session() as session:
        ids, records = crud.experience_records(session, action, object_name)
    if not ids:
        what = f"action {action!r}" + (f" and object {object_name!r}" if object_name else "")
        raise LearningError(f"no stored experiences of {what}; POST /v1/experiences first", field="action")
    model = learn_model(spec, records, object_name, entropy_threshold=entropy_threshold,
                        metadata={"source": "api", "experience_count": len(ids)})
    return crud.add_model(services.db, action, object_name, model.to_json(), ids)


def model_entry(services: Services, model_id: int) -> tuple[ModelRow, Any]:
    entry = services.models.get(model_id)
    if entry is None:
        raise NotFound(f"model {model_id} not found", field="model_id")
    return entry


def _violated(v: Sequence[Sequence[str]]) -> list[dict[str, Any]]:
    return [{"relation": r, "expected": json_value(e), "actual": json_value(a)} for r, e, a in v]


class Drawn:
    """Sampled candidates before storage: the sample rows and what the response needs."""

    def __init__(self, body: Any, seed: int, result: Any, rejections: list[Any], explanations: list[Any], rows: list[dict[str, Any]]) -> None:
        self.body, self.seed, self.result, self.rejections, self.explanations, self.rows = body, seed, result, rejections, explanations, rows


def sample_method(body: Any) -> str:
    """The sampling method a request asks for: ``method``, else the older ``verify`` flag, else guided."""
    from reasoning.sample import DEFAULT_METHOD

    if body.method is not None:
        if body.verify is not None and body.verify != (body.method != "r_minus"):
            raise InputError(f"verify={str(body.verify).lower()} contradicts method {body.method!r}", field="verify")
        return str(body.method)
    return DEFAULT_METHOD if body.verify is None else ("r_plus" if body.verify else "r_minus")


def draw(services: Services, model_id: int, body: Any) -> Drawn:
    """Algorithm 2 plus an explanation per accepted sample; rejected candidates up to the cap."""
    from reasoning.explain import explain
    from reasoning.sample import sample_parameters

    _, model = model_entry(services, model_id)
    seed = body.seed if body.seed is not None else secrets.randbits(32)
    cap = services.settings.max_stored_rejections
    # small batches for small counts: fewer candidates grounded per request (same seeded stream)
    batch = 64 if body.count <= 16 else None
    method = sample_method(body)
    result = sample_parameters(model, body.context, count=body.count, method=method, tau=body.tau, seed=seed, trace=cap > 0,
                               batch_size=batch)
    rejections = result.rejections[:cap]
    explanations = [explain(model, body.context, s.parameters, tau=body.tau).to_json() if result.verified else None
                    for s in result.samples]
    accepted_by = {"guided": [f"guided: clingo verified mode {result.mode} and F >= tau {body.tau:g} at the sample, the best of its group"],
                   "r_plus": [], "r_minus": []}[method]
    common = {"model_id": model_id, "context": body.context, "verified": result.verified, "seed": seed}
    rows = [dict(common, candidate=s.id, parameters=s.parameters, accepted=True, mode=s.mode, success_mean=_finite(s.success_mean),
                 success_std=_finite(s.success_std), reasons=accepted_by, violated=[], explanation=e)
            for s, e in zip(result.samples, explanations)]
    rows += [dict(common, candidate=r.id, parameters=r.parameters, accepted=False, mode=result.mode, success_mean=r.success_mean,
                  success_std=r.success_std, reasons=list(r.reasons), violated=_violated(r.violated), explanation=None) for r in rejections]
    return Drawn(body, seed, result, rejections, explanations, rows)


def sample_response(drawn: Drawn, ids: Sequence[int]) -> dict[str, Any]:
    """The response of POST /v1/models/{id}/sample, with the stored ids."""
    body, result = drawn.body, drawn.result
    n = len(result.samples)
    samples = [{"id": i, "parameters": s.parameters, "mode": s.mode, "success_mean": _finite(s.success_mean),
                "success_std": _finite(s.success_std), "explanation": e} for i, s, e in zip(ids, result.samples, drawn.explanations)]
    rejected = []
    if body.include_rejected:
        rejected = [{"id": i, "parameters": r.parameters, "reasons": list(r.reasons), "violated": _violated(r.violated)}
                    for i, r in zip(ids[n:], drawn.rejections)]
    summary = {"candidates": result.candidates, "rejected": result.rejected, "stored_rejected": len(drawn.rejections),
               "by_literal": result.by_literal, "seed": drawn.seed, "mode": result.mode, "verified": result.verified, "method": result.method}
    return {"samples": samples, "rejected": rejected, "summary": summary}


def sample(services: Services, model_id: int, body: Any) -> dict[str, Any]:
    """Algorithm 2 with storage (blocking): every accepted and (up to the cap) rejected candidate
    becomes a sample row, so its id answers /v1/samples/{id}/why later."""
    drawn = draw(services, model_id, body)
    return sample_response(drawn, services.writer.submit(drawn.rows).result())


def _finite(x: float) -> float | None:
    return None if x != x else float(x)


def get_sample(services: Services, sample_id: int) -> SampleRow:
    with services.db.session() as session:
        row = crud.get_sample(session, sample_id)
    if row is None:
        raise NotFound(f"sample {sample_id} not found", field="sample_id")
    return row


def why(services: Services, sample_id: int) -> dict[str, Any]:
    """Why a stored candidate was accepted or rejected: the stored reasons plus the explanation
    (literals, margins and, for a rejection, the verified counterfactual fix)."""
    from reasoning.explain import explain

    row = get_sample(services, sample_id)
    explanation = row.explanation
    if explanation is None:
        _, model = model_entry(services, row.model_id)
        explanation = explain(model, row.context, row.parameters).to_json()
    if not row.accepted or row.reasons:
        reasons = list(row.reasons)  # rejections, and guided acceptances (which name F's check)
    else:
        reasons = ["all preconditions of mode " + row.mode + " hold"] if row.verified else ["accepted without verification (R-)"]
    return {"id": row.id, "accepted": row.accepted, "status": "accepted" if row.accepted else "rejected", "reasons": reasons,
            "explanation": explanation}


def check_parameters(spec: Any, parameters: Any, field: str = "parameters", bounded: bool = False) -> None:
    """Parameters of ``spec`` (names, finite numbers); with ``bounded`` also within the spec's bounds."""
    from rules.experiences import parse_parameters

    values = parse_parameters(spec, parameters, field, InputError)
    if bounded:
        for p, v in zip(spec.parameters, values.tolist()):
            if not p.low <= v <= p.high:
                raise InputError(f"must be within [{p.low:g}, {p.high:g}] {p.unit}".rstrip(), field=f"{field}.{p.name}")
