"""In-memory caches: loaded ExecutionModels by id (LRU) and parsed action specs by name.

Model versions and registered specs are immutable, so entries never go stale.
"""
from __future__ import annotations

import threading
from collections import OrderedDict
from typing import TYPE_CHECKING, Any

from rules.errors import UnknownActionError

from . import crud
from .db import Database

if TYPE_CHECKING:
    from reasoning.model import ExecutionModel
    from rules.spec import ActionSpec

    from .tables import ModelRow

__all__ = ["ModelCache", "SpecResolver"]


class ModelCache:
    """ExecutionModel by model id; building one from JSON costs a Cholesky, so keep the hot ones."""

    def __init__(self, db: Database, size: int = 32) -> None:
        self.db = db
        self.size = size
        self._models: OrderedDict[int, tuple[ModelRow, ExecutionModel]] = OrderedDict()
        self._lock = threading.Lock()

    def cached(self, model_id: int) -> bool:
        """Whether the model is loaded (so using it costs no database read)."""
        return model_id in self._models

    def get(self, model_id: int) -> "tuple[ModelRow, ExecutionModel] | None":
        with self._lock:
            hit = self._models.get(model_id)
            if hit is not None:
                self._models.move_to_end(model_id)
                return hit
        with self.db.session() as session:
            row = crud.get_model(session, model_id)
        if row is None:
            return None
        from reasoning.model import ExecutionModel

        entry = (row, ExecutionModel.from_json(row.document))
        with self._lock:
            self._models[model_id] = entry
            while len(self._models) > self.size:
                self._models.popitem(last=False)
        return entry


class SpecResolver:
    """Action specs: the shipped ones (and $EXECPLAIN_ACTIONS_PATH) first, then those registered
    through the API."""

    def __init__(self, db: Database) -> None:
        self.db = db
        self._registered: dict[str, ActionSpec] = {}
        self._lock = threading.Lock()

    def shipped(self, name: str) -> "ActionSpec | None":
        from rules.spec import list_actions, load_action

        return load_action(name) if name in list_actions() else None

    def get(self, name: Any, field: str = "action") -> "ActionSpec":
        if not isinstance(name, str):
            raise UnknownActionError(f"expected an action name, got {name!r}", field=field)
        spec = self.shipped(name)
        if spec is not None:
            return spec
        with self._lock:
            if name in self._registered:
                return self._registered[name]
        with self.db.session() as session:
            row = crud.get_action(session, name)
        if row is None:
            from rules.spec import list_actions

            raise UnknownActionError(f"unknown action {name!r}; known: {', '.join(self.names(list_actions()))}", field=field)
        from rules.spec import spec_from_dict

        spec = spec_from_dict(row.spec)
        with self._lock:
            self._registered[name] = spec
        return spec

    def names(self, shipped: list[str] | None = None) -> list[str]:
        from rules.spec import list_actions

        with self.db.session() as session:
            registered = [r.name for r in crud.list_action_rows(session)]
        return sorted(set(shipped if shipped is not None else list_actions()) | set(registered))
