"""Action specs: an action declared as data (JSON), validated into frozen dataclasses.

A spec holds what the paper's Sec. III-B/D calls the modelled knowledge of an action: its kind
(free or constrained), context fields, parameter vector (names, units, bounds), the feature map
g(E) with its constraint dimensions, the relation vocabulary r(E) (eq. 8-10), the qualitative
mode relation, domain axioms and which parameter drives which relation.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from .errors import SpecError, UnknownActionError
from .spec_check import validate_spec
from .spec_types import ASP_NAME, SPEC_SCHEMA, ActionSpec, Axiom, ContextField, Feature, ModeRelation, Parameter, Relation

__all__ = [
    "ActionSpec",
    "Axiom",
    "ContextField",
    "Feature",
    "Parameter",
    "Relation",
    "ModeRelation",
    "load_action",
    "paper_action",
    "list_actions",
    "action_origin",
    "spec_from_dict",
    "SPEC_SCHEMA",
]


def spec_from_dict(raw: Mapping[str, Any]) -> ActionSpec:
    """Validate a spec document; every problem raises SpecError naming the entry (see rules.spec_check)."""
    return validate_spec(raw)


def _search_dirs() -> list[Path]:
    extra = [Path(p) for p in os.environ.get("EXECPLAIN_ACTIONS_PATH", "").split(os.pathsep) if p]
    return extra + [Path(str(resources.files("execplain.rules") / "specs"))]


def list_actions() -> list[str]:
    """Names of the shipped actions and those in ``$EXECPLAIN_ACTIONS_PATH`` directories."""
    return sorted({p.stem for d in _search_dirs() if d.is_dir() for p in d.glob("*.json")})


@cache
def _load_file(path: str) -> ActionSpec:
    try:
        raw = json.loads(Path(path).read_text())
    except json.JSONDecodeError as exc:
        raise SpecError(f"{path}: invalid JSON at line {exc.lineno}: {exc.msg}") from None
    except UnicodeDecodeError:
        raise SpecError(f"{path}: not UTF-8 text") from None
    try:
        return spec_from_dict(raw)
    except SpecError as exc:  # name the file as well as the entry
        raise SpecError(exc.message, field=f"{path}: {exc.field}" if exc.field else path) from None


def action_origin(name: str) -> Literal["user", "shipped"] | None:
    """Where ``load_action(name)`` finds the spec: a ``$EXECPLAIN_ACTIONS_PATH`` directory
    ("user", which shadows a shipped spec of the same name), ``rules/specs`` ("shipped"), or None."""
    if not isinstance(name, str) or not ASP_NAME.match(name):
        return None
    dirs = _search_dirs()
    for d in dirs[:-1]:
        if (d / f"{name}.json").is_file():
            return "user"
    return "shipped" if (dirs[-1] / f"{name}.json").is_file() else None


def load_action(name: str) -> ActionSpec:
    """The spec named ``name``: user directories first, then the ones shipped in ``rules/specs``."""
    if not isinstance(name, str) or not ASP_NAME.match(name):
        raise UnknownActionError(f"unknown action {name!r}", field="action")
    for d in _search_dirs():
        path = d / f"{name}.json"
        if path.is_file():
            return _load_file(str(path))
    raise UnknownActionError(f"unknown action {name!r}; known: {', '.join(list_actions())}", field="action")


def paper_action(name: str) -> ActionSpec:
    """The paper's own spec of a shipped action where execplain's differs (``rules/specs/paper``:
    the pull with the duration itself as F's feature, for the paper's Algorithm 2 as published);
    otherwise (and where a user directory shadows the shipped spec) :func:`load_action`."""
    if action_origin(name) == "shipped":
        path = Path(str(resources.files("execplain.rules") / "specs" / "paper")) / f"{name}.json"
        if path.is_file():
            return _load_file(str(path))
    return load_action(name)
