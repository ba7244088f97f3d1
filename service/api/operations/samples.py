"""Sampling with storage (Algorithm 2 plus an explanation per accepted sample) and stored samples' why."""

from __future__ import annotations

import random
import secrets
from collections.abc import Sequence
from concurrent.futures import Future
from typing import TYPE_CHECKING, Any

from execplain.reasoning.explain import explain
from execplain.reasoning.sample import sample_parameters
from execplain.reasoning.samplers import sampler_for

from ...store import crud
from ...store.idempotency import IdempotentRequest
from ...store.tables import SampleRow
from ..deps import Services
from ..errors import NotFound
from .models import model_entry

if TYPE_CHECKING:
    from execplain.reasoning.samplers import Sampler

__all__ = ["Drawn", "sampler_of", "draw", "sample_response", "store_drawn", "sample", "get_sample", "why"]


# fresh seeds for requests without one: a process-local generator seeded once from the OS (an OS
# entropy read per request is a system call, which costs ~0.3 ms in a sandboxed server)
_SEEDS = random.Random(secrets.randbits(128))


class Drawn:
    """Sampled candidates before storage: the rows of the accepted and of the stored rejected
    candidates, and what the response needs."""

    def __init__(
        self,
        body: Any,
        seed: int,
        result: Any,
        rejections: list[Any],
        explanations: list[Any],
        accepted_rows: list[dict[str, Any]],
        rejected_rows: list[dict[str, Any]],
    ) -> None:
        self.body, self.seed, self.result, self.rejections, self.explanations = body, seed, result, rejections, explanations
        self.accepted_rows, self.rejected_rows = accepted_rows, rejected_rows


def _finite(doc: dict[str, Any]) -> dict[str, Any]:
    """A sample's JSON with NaN (F not evaluated) as null."""
    for key in ("success_mean", "success_std"):
        x = doc[key]
        doc[key] = None if x != x else float(x)
    return doc


def sampler_of(body: Any) -> "Sampler":
    """The sampler a request names: ``method``, else the older ``verify`` flag, else guided, with
    tau and guided's options (:func:`execplain.reasoning.sampler_for`; contradictions are 422s naming the field)."""

    return sampler_for(
        body.method,
        verify=body.verify,
        tau=body.tau,
        robust_step=getattr(body, "robust_step", None),
        within_data=getattr(body, "within_data", None),
        max_severe_risk=getattr(body, "max_severe_risk", None),
    )


def draw(services: Services, model_id: int, body: Any) -> Drawn:
    """Sampling by the request's sampler; the rejected candidates (up to the cap) only when the
    request asks for them (``include_rejected``), and an explanation per accepted sample when
    asked (``explain``: about as costly as the sampling itself; /why computes it later)."""

    _, model = model_entry(services, model_id)
    seed = body.seed if body.seed is not None else _SEEDS.getrandbits(32)
    cap = services.settings.max_stored_rejections if body.include_rejected else 0
    sampler = sampler_of(body)
    result = sample_parameters(model, body.context, sampler, count=body.count, seed=seed, trace=cap > 0)
    rejections = result.rejections[:cap]
    wanted = result.verified and getattr(body, "explain", False)
    bound = {"max_severe_risk": sampler.max_severe_risk}  # explained against the bound the sampler applied
    explanations = [explain(model, body.context, s.parameters, tau=body.tau, **bound).to_json() if wanted else None for s in result.samples]
    accepted_by = list(sampler.accepted_reasons(result.mode))
    common = {"model_id": model_id, "context": body.context, "verified": result.verified, "seed": seed, "tau": body.tau}
    accepted, rejected = [], []
    for s, e in zip(result.samples, explanations):
        doc = _finite(s.to_json())
        doc.pop("severe_risk")  # in the answer, not a stored column: /why recomputes it from the model
        accepted.append(dict(common, candidate=doc.pop("id"), **doc, accepted=True, reasons=accepted_by, violated=[], explanation=e))
    for r in rejections:  # the rows' columns directly (F's mean and std in their own; drivers are not stored)
        rejected.append(
            dict(
                common,
                candidate=r.id,
                parameters=r.parameters,
                reasons=list(r.reasons),
                violated=[v.to_json() for v in r.violated],
                accepted=False,
                mode=result.mode,
                success_mean=r.success_mean,
                success_std=r.success_std,
                explanation=None,
            )
        )
    return Drawn(body, seed, result, rejections, explanations, accepted, rejected)


def sample_response(drawn: Drawn, ids: Sequence[int], rejected_ids: Sequence[int] = ()) -> dict[str, Any]:
    """The response of POST /v1/models/{id}/sample, with the stored ids (of the rejected
    candidates when the request asked for them)."""
    body, result = drawn.body, drawn.result
    samples = [dict(_finite(s.to_json()), id=i, explanation=e) for i, s, e in zip(ids, result.samples, drawn.explanations)]
    rejected = [dict(r.to_json(), id=i) for i, r in zip(rejected_ids, drawn.rejections)] if body.include_rejected else []
    summary = {**result.summary(), "stored_rejected": len(drawn.rejections), "seed": drawn.seed}
    return {"samples": samples, "rejected": rejected, "summary": summary}


def store_drawn(services: Services, drawn: Drawn, idem: IdempotentRequest | None = None) -> "Future[dict[str, Any]]":
    """Queue the rows with the group-commit writer (one per returned sample, then the rejected
    candidates the request asked for, in one transaction with the stored answer under ``idem``);
    the future gives the response once they are committed."""
    n = len(drawn.accepted_rows)
    answer = lambda ids: sample_response(drawn, ids[:n], ids[n:])  # noqa: E731
    ids = services.writer.submit(drawn.accepted_rows + drawn.rejected_rows, idem, answer)
    out: Future[dict[str, Any]] = Future()

    def done(f: "Future[list[int]]") -> None:
        try:
            out.set_result(answer(f.result()))
        except BaseException as exc:
            out.set_exception(exc)

    ids.add_done_callback(done)
    return out


def sample(services: Services, model_id: int, body: Any, idem: IdempotentRequest | None = None) -> dict[str, Any]:
    """Sampling with storage (blocking): every returned sample, and with ``include_rejected`` every
    rejected candidate up to the cap, becomes a sample row, so its id answers /v1/samples/{id}/why later."""
    return store_drawn(services, draw(services, model_id, body), idem).result()


def get_sample(services: Services, sample_id: int) -> SampleRow:
    with services.db.session() as session:
        row = crud.get_sample(session, sample_id)
    if row is None:
        raise NotFound(f"sample {sample_id} not found", field="sample_id")
    return row


def why(services: Services, sample_id: int) -> dict[str, Any]:
    """Why a stored candidate was accepted or rejected: the stored reasons plus the explanation
    (literals, margins and, for a rejection, the verified counterfactual fix), F judged against
    the tau of the request that drew it (rows stored before tau was kept: the default 0.5)."""

    row = get_sample(services, sample_id)
    explanation = row.explanation
    if explanation is None:
        _, model = model_entry(services, row.model_id)
        kept: dict[str, Any] = {} if row.tau is None else {"tau": row.tau}  # rows stored before tau was kept: explain's default
        explanation = explain(model, row.context, row.parameters, **kept).to_json()
    if not row.accepted or row.reasons:
        reasons = list(row.reasons)  # rejections, and guided acceptances (which name F's check)
    else:
        reasons = ["all preconditions of mode " + row.mode + " hold"] if row.verified else ["accepted without verification (R-)"]
    return {
        "id": row.id,
        "accepted": row.accepted,
        "status": "accepted" if row.accepted else "rejected",
        "reasons": reasons,
        "explanation": explanation,
    }
