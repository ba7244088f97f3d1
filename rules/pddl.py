"""Export of learned preconditions as a PDDL domain: one action whose precondition is the
disjunction over modes of (mode predicate and the mode's literals). No effects: execplain learns
when an action succeeds, not what it changes (said so in the domain's comment)."""
from __future__ import annotations

from collections.abc import Mapping

from .learn import ModePreconditions
from .spec import ActionSpec

__all__ = ["pddl_domain", "pddl_name"]

_KEYWORDS = {"and", "or", "not", "imply", "exists", "forall", "when", "either", "define", "domain", "problem", "object",
             "number", "at", "over", "start", "end", "all", "increase", "decrease", "assign", "scale-up", "scale-down"}


def pddl_name(name: str) -> str:
    """A PDDL-safe identifier: lower case, '_' as '-', keywords prefixed."""
    out = name.lower().replace("_", "-")
    return f"r-{out}" if out in _KEYWORDS else out


def _atom(spec: ActionSpec, relation: str, value: bool | str) -> str:
    if isinstance(value, bool):
        atom = f"({pddl_name(relation)})"
        return atom if value else f"(not {atom})"
    return f"({pddl_name(relation + '_' + value)})"


def pddl_domain(spec: ActionSpec, preconditions: Mapping[str, ModePreconditions], object_name: str | None = None) -> str:
    """The PDDL domain text (deterministic)."""
    predicates = []
    for rel in spec.relations:
        if rel.is_boolean:
            predicates.append(f"({pddl_name(rel.name)})")
        else:
            predicates += [f"({pddl_name(rel.name + '_' + v)})" for v in rel.values]
    mode_pred = {m: f"(mode-{pddl_name(m)})" for m in spec.modes}
    predicates += list(mode_pred.values())
    branches = []
    for mode in spec.modes:
        mp = preconditions.get(mode)
        if mp is None or not mp.learned:
            continue
        lits = [mode_pred[mode]] + [_atom(spec, l.relation, l.value) for l in mp.preconditions]
        branches.append("(and " + " ".join(lits) + ")")
    pre = branches[0] if len(branches) == 1 else "(or " + " ".join(branches) + ")"
    title = f"{spec.name}" + (f" on {object_name}" if object_name else "")
    return "\n".join([
        f"; execplain: learned preconditions of {title}, one branch per qualitative mode.",
        "; The action has no effects: execplain learns when it succeeds, not what it changes.",
        f"(define (domain execplain-{pddl_name(spec.name)})",
        "  (:requirements :strips :negative-preconditions :disjunctive-preconditions)",
        "  (:predicates " + " ".join(predicates) + ")",
        f"  (:action {pddl_name(spec.name)}",
        "    :parameters ()",
        f"    :precondition {pre}",
        "    :effect (and))",
        ")",
        "",
    ])
