"""Lifelong learning in the service: new model versions from the experiences stored since a version.

For the latest version of every (action, object), the learner counts the stored experiences newer
than the newest one that version learned from. A policy decides when to learn: every
``learn_every_n`` new experiences, or ``learn_every_s`` seconds after the version if any arrived
(settings, 0 = off). The new version is :func:`execplain.reasoning.update.update_model` of the old one
(R's counts and F's statistics grow; no refit), except that a full relearn from every stored
experience is scheduled when the data has grown by ``refit_growth`` since F's hyperparameters
were fitted, or when the update found them drifted. Versions stay immutable; each one names its
parent version and the range of experience ids it added in ``metadata.lineage``.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from sqlalchemy import func, select

from execplain.reasoning.model import ExecutionModel, learn_model
from execplain.reasoning.update import update_model
from execplain.rules.errors import ExecplainError

from .store import crud
from .store.db import Database
from .store.learn_queue import LearnQueue
from .store.tables import ExperienceRow, ModelRow

__all__ = ["LearnPolicy", "BackgroundLearner"]

log = logging.getLogger("execplain.learner")


@dataclass(frozen=True)
class LearnPolicy:
    """When to learn a new version: N new experiences, or T seconds with any; refit at growth x."""

    every_n: int = 0
    every_s: float = 0.0
    refit_growth: float = 2.0

    @property
    def enabled(self) -> bool:
        return self.every_n > 0 or self.every_s > 0

    def due(self, new: int, age_s: float) -> bool:
        return new > 0 and ((self.every_n > 0 and new >= self.every_n) or (self.every_s > 0 and age_s >= self.every_s))


class BackgroundLearner:
    """Runs :meth:`step` every ``poll_s`` seconds in a daemon thread (``start``/``stop``)."""

    def __init__(
        self,
        db: Database,
        policy: LearnPolicy,
        poll_s: float = 1.0,
        clock: Callable[[], float] = time.time,
        queue: LearnQueue | None = None,
    ) -> None:
        self.db, self.policy, self.poll_s, self.clock = db, policy, poll_s, clock
        self.queue = queue  # the requests' learn queue: a key a learn holds or awaits is left for the next pass
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()  # one step at a time (thread and explicit calls)

    def _latest_versions(self) -> list[ModelRow]:
        with self.db.session() as session:
            newest = (
                select(ModelRow.action, ModelRow.object_key, func.max(ModelRow.version).label("v"))
                .group_by(ModelRow.action, ModelRow.object_key)
                .subquery()
            )
            stmt = select(ModelRow).join(
                newest,
                (ModelRow.action == newest.c.action) & (ModelRow.object_key == newest.c.object_key) & (ModelRow.version == newest.c.v),
            )
            rows = list(session.scalars(stmt))
            for r in rows:
                session.expunge(r)
            return rows

    def _since(self, row: ModelRow, last_id: int) -> tuple[list[int], list[dict[str, Any]]]:
        with self.db.session() as session:
            stmt = select(ExperienceRow.id, ExperienceRow.record).where(ExperienceRow.action == row.action, ExperienceRow.id > last_id)
            if row.object is not None:
                stmt = stmt.where(ExperienceRow.object == row.object)
            pairs = list(session.execute(stmt.order_by(ExperienceRow.id)))
        return [int(i) for i, _ in pairs], [r for _, r in pairs]

    def step(self) -> list[ModelRow]:
        """Learn every version the policy says is due; returns the new rows."""
        made = []
        with self._lock:
            for row in self._latest_versions():
                if self.queue is None:
                    new = self._learn_due(row)
                else:
                    with self.queue.turn(row.action, row.object, wait=False) as ours:
                        new = self._learn_due(row) if ours else None
                if new is not None:
                    made.append(new)
        return made

    def _learn_due(self, row: ModelRow) -> ModelRow | None:
        """The next version after ``row`` if the policy says one is due (None if not, or if it cannot be learned yet)."""

        last = max(row.experience_ids, default=0)
        ids, records = self._since(row, last)
        created = row.created_at.timestamp() if row.created_at is not None else 0.0
        if not self.policy.due(len(ids), self.clock() - created):
            return None
        try:
            parent = ExecutionModel.from_json(row.document)
            model = update_model(
                parent, records, refit="never", parent=f"model {row.id}", source={"experience_ids": [ids[0], ids[-1]], "count": len(ids)}
            )
            u = model.metadata["update"]
            all_ids = list(row.experience_ids) + ids
            if u["refit_needed"] or model.success_model.n_train >= self.policy.refit_growth * u["n_at_hyperparameter_fit"]:
                with self.db.session() as session:
                    all_ids, everything = crud.experience_records(session, row.action, row.object)
                model = learn_model(parent.spec, everything, row.object, entropy_threshold=parent.entropy_threshold)
                model.metadata.update(
                    lineage={
                        "parent": f"model {row.id}",
                        "refit": "drift" if u["refit_needed"] else "growth",
                        "source": {"experience_ids": [all_ids[0], all_ids[-1]], "count": len(all_ids)},
                        "n_at_hyperparameter_fit": model.success_model.n_train,
                    }
                )
        except ExecplainError as exc:  # e.g. a mode tried and never successful: wait for more data
            log.warning("no new version of %s/%s: %s", row.action, row.object, exc)
            return None
        new = crud.add_model(self.db, row.action, row.object, model.to_json(), all_ids)
        log.info("learned version %d of %s/%s from %d new experiences", new.version, row.action, row.object, len(ids))
        return new

    def _run(self) -> None:
        while not self._stop.wait(self.poll_s):
            try:
                self.step()
            except Exception:  # the learner must not die with one bad pass
                log.exception("background learning failed")

    def start(self) -> None:
        if self.policy.enabled and self._thread is None:
            self._thread = threading.Thread(target=self._run, name="execplain-learner", daemon=True)
            self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=30)
            self._thread = None
