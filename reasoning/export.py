"""A model's learned rules in three forms: words (with support and entropy), ASP, PDDL."""

from __future__ import annotations

from execplain.rules.errors import InputError
from execplain.rules.pddl import pddl_domain

from .grounding import ModelView

__all__ = ["export", "FORMATS"]

FORMATS = ("asp", "pddl", "text")


def export(model: ModelView, fmt: str) -> str:
    """The model as ``asp`` (the verified program), ``pddl`` (a domain) or ``text``."""
    if fmt == "asp":
        return model.program
    if fmt == "pddl":
        return pddl_domain(model.spec, model.preconditions, model.object_name)
    if fmt == "text":
        return model.describe() + "\n"
    raise InputError(f"format must be one of {list(FORMATS)}, got {fmt!r}", field="format")
