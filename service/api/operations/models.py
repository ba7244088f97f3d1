"""Model versions: learning one from the stored experiences, the public form, the loaded model."""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from execplain.reasoning.export import export as export_
from execplain.reasoning.model import learn_model
from execplain.rules.errors import ExperienceError, LearningError

from ...limits import LimitReached
from ...store import crud
from ...store.idempotency import IdempotentRequest, KeyTaken, find, save
from ...store.learn_queue import LearnQueueFull
from ...store.tables import ModelRow
from ..deps import Services
from ..errors import NotFound

if TYPE_CHECKING:
    from execplain.reasoning.model import ExecutionModel

__all__ = ["model_public", "learn", "model_entry", "export"]

LEARN_RETRY_AFTER_S = 5  # Retry-After when too many learns of one action and object wait (a learn takes a second or a few)


def model_public(row: ModelRow, with_ids: bool = False) -> dict[str, Any]:
    doc = row.document
    modes = {name: {k: m.get(k) for k in ("learned", "n_experiences", "n_successes", "preconditions")} for name, m in doc["modes"].items()}
    return {
        "id": row.id,
        "action": row.action,
        "object": row.object,
        "version": row.version,
        "n_experiences": row.n_experiences,
        "entropy_threshold": row.entropy_threshold,
        "modes": modes,
        "severity_model": doc.get("severity_model") is not None,
        "created_at": row.created_at,
        "experience_ids": list(row.experience_ids) if with_ids else None,
        "metadata": doc.get("metadata") or {},
    }


def learn(
    services: Services,
    action: str,
    object_name: str | None,
    entropy_threshold: float,
    idem: IdempotentRequest | None = None,
    answer: Callable[[ModelRow], Any] | None = None,
    *,
    noise: float | None = None,
    seed: int | None = None,
) -> ModelRow:
    """Learn a new model version from every stored experience of (action, object); ``noise`` and
    ``seed`` (the GP fit's random state) reach the learner only when given (the CLI's settings).
    With ``idem``, ``answer(row)`` is stored under its key in the transaction that stores the version."""

    spec = services.specs.get(action)
    try:
        with services.learns.turn(action, object_name):  # one learn of (action, object) at a time, in every worker process
            return _learn(services, spec, action, object_name, entropy_threshold, idem, answer, noise, seed)
    except LearnQueueFull as exc:
        what = f"action {action!r}" + (f" and object {object_name!r}" if object_name is not None else "")
        raise LimitReached(
            f"a learn of {what} is running and {exc.waiting} more wait for it, the most that may wait "
            "(EXECPLAIN_MAX_WAITING_LEARNS); retry when they are done",
            field="object" if object_name is not None else "action",
            status=409,
            code="busy",
            retry_after_s=LEARN_RETRY_AFTER_S,
        ) from None


def _learn(
    services: Services,
    spec: Any,
    action: str,
    object_name: str | None,
    entropy_threshold: float,
    idem: IdempotentRequest | None,
    answer: Callable[[ModelRow], Any] | None,
    noise: float | None,
    seed: int | None,
) -> ModelRow:
    with services.db.session() as session:
        ids, records = crud.experience_records(session, action, object_name)
    chosen_by = "action" if object_name is None else "object"  # the body field that picked the experiences
    if not ids:
        what = f"action {action!r}" + (f" and object {object_name!r}" if object_name is not None else "")
        raise LearningError(f"no stored experiences of {what}; POST /v1/experiences first", field=chosen_by)
    settings: dict[str, Any] = {}
    if noise is not None:
        settings["noise"] = noise
    if seed is not None:
        settings["random_state"] = seed
    try:
        model = learn_model(
            spec,
            records,
            object_name,
            entropy_threshold=entropy_threshold,
            **settings,
            metadata={"source": "api", "experience_count": len(ids)},
        )
    except (LearningError, ExperienceError) as exc:
        m = re.match(r"experiences\[(\d+)\]", exc.field or "")
        if m is not None:  # the index is into the stored records (one stored before its checks existed): name it by id
            raise LearningError(
                f"stored experience {ids[int(m.group(1))]}{exc.field[m.end() :]}: {exc.message}",  # type: ignore[index]
                field=chosen_by,
            ) from None
        if isinstance(exc, ExperienceError):
            raise
        if exc.field is not None:
            raise
        # the core speaks of the experiences as a whole (none, all failures): the field that chose them
        raise LearningError(exc.message, field=chosen_by) from None

    def keep_answer(session: Any, row: ModelRow) -> None:
        conn = session.connection()
        stored = find(conn, idem)  # type: ignore[arg-type]
        if stored is not None:  # a duplicate committed while this one was learning
            raise KeyTaken(idem, stored)  # type: ignore[arg-type]
        save(conn, idem, 201, answer(row) if answer is not None else {"id": row.id})  # type: ignore[arg-type]

    row = crud.add_model(services.db, action, object_name, model.to_json(), ids, within=keep_answer if idem is not None else None)
    services.counts.invalidate()
    return row


def model_entry(services: Services, model_id: int) -> "tuple[ModelRow, ExecutionModel]":
    entry = services.models.get(model_id)
    if entry is None:
        raise NotFound(f"model {model_id} not found", field="model_id")
    return entry


def export(services: Services, model_id: int, fmt: str) -> str:
    """The model's rules as ``asp`` (the verified program), ``pddl`` or ``text`` (reasoning.export)."""

    _, model = model_entry(services, model_id)
    return export_(model, fmt)
