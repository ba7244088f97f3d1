"""Learned preconditions in words, one line per literal, for people reading a model."""

from __future__ import annotations

from collections.abc import Mapping

from .learn import Literal, ModePreconditions, each_mode
from .names import quoted
from .spec import ActionSpec
from .vocabulary import Value, literal_key, value_to_asp

__all__ = ["literal_text", "describe_preconditions"]


def literal_text(spec: ActionSpec, relation: str, value: Value) -> str:
    """The spec's sentence for ``relation = value``, or a generic one."""
    rel = spec.relations[spec.relation_index(relation)]
    key = value_to_asp(value)
    if key in rel.text:
        return rel.text[key]
    if isinstance(value, bool):
        return f"{relation} holds" if value else f"{relation} does not hold"
    return f"{relation} is {value}"


def _literal_line(spec: ActionSpec, lit: Literal, n: int) -> str:
    sign = literal_key(lit.relation, lit.value).replace("=", " = ")
    return f"  - {sign:<22} {literal_text(spec, lit.relation, lit.value)} (P={lit.probability:.2f}, H={lit.entropy:.3f}, support {lit.support}/{n})"


def describe_preconditions(spec: ActionSpec, preconditions: Mapping[str, ModePreconditions], object_name: str | None = None) -> str:
    """A readable summary: per mode, the learned literals with probability, entropy and support."""
    head = f"Preconditions of {spec.name}" + (f" on {quoted(object_name)}" if object_name else "")
    lines = [head + ":"]
    for mp in each_mode(spec, preconditions):
        label = f"mode {mp.mode}" if spec.mode else "single mode"
        if spec.mode:
            label += f" ({spec.mode.name} = {mp.mode})"
        if not mp.learned:
            lines.append(f"{label}: not learned (no successful experience)")
            continue
        lines.append(f"{label}: {len(mp.preconditions)} literals from {mp.n_successes} successes of {mp.n_experiences} experiences")
        lines += [_literal_line(spec, lit, mp.n_successes) for lit in mp.preconditions]
    return "\n".join(lines)
