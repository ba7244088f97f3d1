"""Transfer outcomes: per (action, new object, source object) the successes and failures of
executions on the new object with the source's transferred model (its Beta counts)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from datetime import datetime
from typing import Any

from sqlalchemy import Integer, String, UniqueConstraint, select
from sqlalchemy.orm import Mapped, Session, mapped_column

from .tables import Base, ModelRow, UTCDateTime, utcnow

__all__ = ["TransferOutcomeRow", "record_outcomes", "outcome_counts", "transfer_source"]


class TransferOutcomeRow(Base):
    """The running Beta counts of one transfer (source object's model used for a target object)."""

    __tablename__ = "transfer_outcomes"
    __table_args__ = (UniqueConstraint("action", "target", "source", name="uq_transfer_outcomes"),)
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    action: Mapped[str] = mapped_column(String(128))
    target: Mapped[str] = mapped_column(String(256))
    source: Mapped[str] = mapped_column(String(256))
    successes: Mapped[int] = mapped_column(Integer, default=0)
    failures: Mapped[int] = mapped_column(Integer, default=0)
    updated_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utcnow, onupdate=utcnow)


def transfer_source(row: ModelRow | None) -> str | None:
    """The source object of a transferred model version (None for a model learned from its own object)."""
    if row is None:
        return None
    section = (row.document.get("metadata") or {}).get("transfer")
    if not isinstance(section, Mapping) or section.get("replaced_by_own_model"):
        return None
    source = section.get("source") or {}
    return source.get("object") if isinstance(source, Mapping) else None


def record_outcomes(session: Session, records: Sequence[Mapping[str, Any]]) -> int:
    """Count each experience proposed by a transferred model version (``model_id``) as a success
    or failure of that transfer; returns how many were counted. Runs in the caller's transaction."""
    model_ids = {r.get("model_id") for r in records}
    ids = sorted(i for i in model_ids if isinstance(i, int) and not isinstance(i, bool))
    if not ids:
        return 0
    sources = {
        row.id: (row.action, row.object, transfer_source(row)) for row in session.scalars(select(ModelRow).where(ModelRow.id.in_(ids)))
    }
    tally: dict[tuple[str, str, str], list[int]] = {}
    for r in records:
        action, target, source = sources.get(r.get("model_id"), (None, None, None))  # type: ignore[arg-type]
        if source is None or target is None or r.get("object") != target:
            continue
        tally.setdefault((action, target, source), [0, 0])[0 if r.get("success") else 1] += 1
    for (action, target, source), (s, f) in tally.items():
        row = session.scalar(
            select(TransferOutcomeRow).where(
                TransferOutcomeRow.action == action, TransferOutcomeRow.target == target, TransferOutcomeRow.source == source
            )
        )
        if row is None:
            session.add(TransferOutcomeRow(action=action, target=target, source=source, successes=s, failures=f))
        else:
            row.successes += s
            row.failures += f
    return sum(s + f for s, f in tally.values())


def outcome_counts(session: Session, action: str, target: str) -> tuple[dict[str, tuple[int, int]], dict[str, tuple[int, int]]]:
    """(outcomes on ``target`` per source, outcomes on every other target per source)."""
    own: dict[str, tuple[int, int]] = {}
    history: dict[str, list[int]] = {}
    for row in session.scalars(select(TransferOutcomeRow).where(TransferOutcomeRow.action == action)):
        if row.target == target:
            own[row.source] = (row.successes, row.failures)
        else:
            h = history.setdefault(row.source, [0, 0])
            h[0] += row.successes
            h[1] += row.failures
    return own, {k: (v[0], v[1]) for k, v in history.items()}
