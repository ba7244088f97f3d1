"""In-memory caches: loaded ExecutionModels by id (LRU) and parsed action specs by name.

Model versions are immutable, so model entries never go stale; a registered spec may be
replaced, so its entry is checked against the stored document.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import TYPE_CHECKING, Any

from execplain.reasoning.model import ExecutionModel
from execplain.rules.errors import UnknownActionError
from execplain.rules.spec import action_origin, list_actions, load_action, spec_from_dict

from . import crud
from .db import Database

if TYPE_CHECKING:
    from execplain.reasoning.model import ExecutionModel
    from execplain.rules.spec import ActionSpec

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

        entry = (row, ExecutionModel.from_json(row.document))
        with self._lock:
            self._models[model_id] = entry
            while len(self._models) > self.size:
                self._models.popitem(last=False)
        return entry


class SpecResolver:
    """Action specs: the shipped ones first, then those registered through the API, then the
    user's own from ``$EXECPLAIN_ACTIONS_PATH`` (which a registered definition replaces).

    A registered definition can be replaced at run time, by this worker or another, so its row
    is read on each lookup (a primary-key read) and the parsed spec is reused while the row's
    document is unchanged."""

    def __init__(self, db: Database) -> None:
        self.db = db
        self._registered: dict[str, tuple[dict[str, Any], ActionSpec]] = {}
        self._lock = threading.Lock()

    def shipped(self, name: str) -> "ActionSpec | None":
        """The spec shipped in ``rules/specs`` (not shadowed by a user's file), else None."""

        return load_action(name) if action_origin(name) == "shipped" else None

    def origin(self, name: str) -> str | None:
        """ "shipped", "registered" (through the API), "user" ($EXECPLAIN_ACTIONS_PATH) or None."""

        found = action_origin(name)
        if found == "shipped":
            return found
        with self.db.session() as session:
            if crud.get_action(session, name) is not None:
                return "registered"
        return found

    def get(self, name: Any, field: str = "action") -> "ActionSpec":
        if not isinstance(name, str):
            raise UnknownActionError(f"expected an action name, got {name!r}", field=field)

        found = action_origin(name)
        if found == "shipped":
            return load_action(name)
        with self.db.session() as session:
            row = crud.get_action(session, name)
        if row is None:
            if found == "user":
                return load_action(name)

            raise UnknownActionError(f"unknown action {name!r}; known: {', '.join(self.names(list_actions()))}", field=field)
        with self._lock:
            hit = self._registered.get(name)
        if hit is not None and hit[0] == row.spec:
            return hit[1]

        spec = spec_from_dict(row.spec)
        with self._lock:
            self._registered[name] = (row.spec, spec)
        return spec

    def names(self, shipped: list[str] | None = None) -> list[str]:
        with self.db.session() as session:
            registered = crud.action_names(session)
        return sorted(set(shipped if shipped is not None else list_actions()) | set(registered))
