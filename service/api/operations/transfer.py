"""Transfer to an object without a model: candidates from the store, Beta counts from
the transfer_outcomes table, the result stored as a new model version of the new object."""

from __future__ import annotations

from typing import Any

from sqlalchemy import func, select

from execplain.reasoning.model import ExecutionModel
from execplain.reasoning.transfer import TransferError, own_model, transfer_model
from execplain.rules.ontology import load_ontology

from ...store import crud
from ...store.tables import ExperienceRow, ModelRow
from ...store.transfer import outcome_counts, transfer_source
from .. import operations as ops
from ..deps import Services
from ..errors import Conflict

__all__ = ["transfer"]


def _latest_sources(session: Any, action: str, target: str) -> dict[str, ModelRow]:
    """The latest version per object of ``action``, learned from that object's own experiences."""
    latest: dict[str, ModelRow] = {}
    for row in session.scalars(select(ModelRow).where(ModelRow.action == action, ModelRow.object.is_not(None)).order_by(ModelRow.id)):
        if row.object != target and transfer_source(row) is None:
            latest[row.object] = row
    return latest


def transfer(services: Services, action: str, target: str, min_similarity: float, min_own: int) -> dict[str, Any]:
    """A model version for ``target``: its own once it has ``min_own`` experiences with a
    success (reported as replacing the transfer), else the best related object's model."""

    spec = services.specs.get(action)
    onto = load_ontology()
    onto.classify(target)  # an object the ontology does not know is a 422 naming "object"
    with services.db.session() as session:
        n_own = (
            session.scalar(select(func.count(ExperienceRow.id)).where(ExperienceRow.action == action, ExperienceRow.object == target)) or 0
        )
        previous = session.scalars(
            select(ModelRow).where(ModelRow.action == action, ModelRow.object == target).order_by(ModelRow.id.desc())
        ).first()
        sources = _latest_sources(session, action, target)
        outcomes, history = outcome_counts(session, action, target)
    previous_section = None
    if previous is not None:
        previous_section = (previous.document.get("metadata") or {}).get("transfer")
    if n_own >= min_own:
        with services.db.session() as session:
            ids, records = crud.experience_records(session, action, target)
        model = own_model(spec, target, records, previous=previous_section, min_own=min_own)
        if model is not None:
            model.metadata.update({"source": "api", "experience_count": len(ids)})
            if previous_section is None:
                model.metadata["transfer"] = {
                    "target": {"object": target, "class": onto.classify(target)},
                    "replaced_by_own_model": True,
                    "explanation": f"{target!r} has {len(ids)} experiences of its own; its own model is learned from them and no transfer is needed.",
                }
            row = crud.add_model(services.db, action, target, model.to_json(), ids)
            return {
                "model": ops.model_public(row, with_ids=True),
                "transfer": model.metadata["transfer"],
                "explanation": model.metadata["transfer"]["explanation"],
                "replaces_transfer": previous_section is not None,
            }
    models = {str(row.id): ExecutionModel.from_json(row.document) for row in sources.values()}
    try:
        model = transfer_model(action, target, models, ontology=onto, outcomes=outcomes, history=history, min_similarity=min_similarity)
    except TransferError as exc:
        raise Conflict(exc.message, field="object") from None
    section = model.metadata["transfer"]
    source_row = sources[section["source"]["object"]]
    section["source"].update({"model_id": source_row.id, "version": source_row.version})
    for cand in section["candidates"]:
        cand["version"] = sources[cand["object"]].version
    section["own_experiences"] = int(n_own)
    section["own_model_after"] = int(min_own)
    model.metadata.update({"source": "api transfer"})
    row = crud.add_model(services.db, action, target, model.to_json(), list(source_row.experience_ids))
    return {
        "model": ops.model_public(row, with_ids=True),
        "transfer": section,
        "explanation": section["explanation"],
        "replaces_transfer": False,
    }
