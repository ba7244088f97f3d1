"""Export of learned preconditions as a PDDL domain: one action whose precondition is the
disjunction over modes of (mode predicate and the mode's literals). No effects: execplain learns
when an action succeeds, not what it changes (said so in the domain's comment).

:class:`PddlWriter` names every identifier once, like unified-planning's ``PDDLWriter``: lower
case with ``_`` as ``-``, a PDDL keyword prefixed with ``r-``, and a name that would collide with
one already given (PDDL names are case-insensitive) suffixed ``-2``, ``-3``... in declaration
order, so the same model always gives the same text and no two things share a name.
"""

from __future__ import annotations

from collections.abc import Mapping

from .errors import ExportError
from .learn import ModePreconditions, each_mode
from .names import quoted
from .spec import ActionSpec
from .spec_types import ASP_NAME
from .vocabulary import Value

__all__ = ["PDDL_KEYWORDS", "PddlWriter", "pddl_domain", "pddl_name"]

# every reserved word of PDDL 1.2 to 3.1 and PDDL+ (domain and problem sections, requirements,
# effects, durative actions, constraints and preferences, metrics), as unified-planning lists them
PDDL_KEYWORDS = frozenset(
    {
        "define",
        "domain",
        "problem",
        "requirements",
        "types",
        "constants",
        "predicates",
        "functions",
        "objects",
        "init",
        "goal",
        "metric",
        "action",
        "parameters",
        "precondition",
        "effect",
        "durative-action",
        "duration",
        "condition",
        "derived",
        "process",
        "event",
        "constraints",
        "and",
        "or",
        "not",
        "imply",
        "exists",
        "forall",
        "when",
        "either",
        "object",
        "number",
        "at",
        "over",
        "start",
        "end",
        "all",
        "increase",
        "decrease",
        "assign",
        "scale-up",
        "scale-down",
        "minimize",
        "maximize",
        "total-time",
        "is-violated",
        "preference",
        "at-most-once",
        "always",
        "sometime",
        "within",
        "sometime-after",
        "sometime-before",
        "always-within",
        "hold-during",
        "hold-after",
        "atomic",
        "strips",
        "typing",
        "negative-preconditions",
        "disjunctive-preconditions",
        "equality",
        "existential-preconditions",
        "universal-preconditions",
        "quantified-preconditions",
        "conditional-effects",
        "fluents",
        "numeric-fluents",
        "object-fluents",
        "adl",
        "durative-actions",
        "duration-inequalities",
        "continuous-effects",
        "derived-predicates",
        "timed-initial-literals",
        "preferences",
        "action-costs",
        "time",
        "total-cost",
        "domain-name",
        "length",
        "serial",
        "parallel",
        "situation",
        "undefined",
    }
)


def pddl_name(name: str) -> str:
    """A PDDL-safe identifier: lower case, '_' as '-', keywords prefixed (no clash check)."""
    out = name.lower().replace("_", "-")
    return f"r-{out}" if out in PDDL_KEYWORDS else out


class PddlWriter:
    """Writes one learned model (spec + R) as a PDDL domain with unique, keyword-free names."""

    def __init__(self, spec: ActionSpec, preconditions: Mapping[str, ModePreconditions], object_name: str | None = None) -> None:
        self.spec = spec
        self.preconditions = preconditions
        self.object_name = object_name
        for name in (
            spec.name,
            *spec.modes,
            *(r.name for r in spec.relations),
            *(v for r in spec.relations if not r.is_boolean for v in r.values),
        ):
            if not isinstance(name, str) or ASP_NAME.match(name) is None:  # spec names are checked on load; a second wall
                raise ExportError(f"{quoted(str(name)[:40])} is not a name the PDDL writer can write", field="spec")
        self._names: dict[tuple[str, ...], str] = {}
        self._taken: set[str] = set()
        self.action = self._give(("action", spec.name), spec.name)
        self.predicates: list[str] = []
        for rel in spec.relations:
            if rel.is_boolean:
                self.predicates.append(self._give(("relation", rel.name), rel.name))
            else:
                self.predicates += [self._give(("value", rel.name, v), f"{rel.name}_{v}") for v in rel.values]
        self.predicates += [self._give(("mode", m), f"mode_{m}") for m in spec.modes]

    def _give(self, key: tuple[str, ...], source: str) -> str:
        """A fresh identifier for ``source`` (renamed on keyword or clash, deterministically)."""
        base = pddl_name(source)
        name, n = base, 1
        while name in self._taken:
            n += 1
            name = f"{base}-{n}"
        self._taken.add(name)
        self._names[key] = name
        return name

    def name(self, kind: str, *source: str) -> str:
        """The identifier given to a thing: ``("action", name)``, ``("relation", boolean relation)``,
        ``("value", ordinal relation, value)`` or ``("mode", mode)``."""
        return self._names[(kind, *source)]

    def atom(self, relation: str, value: Value) -> str:
        """The PDDL literal of ``relation = value``: ``(p)``, ``(not (p))`` or ``(p-value)``."""
        if isinstance(value, bool):
            atom = f"({self.name('relation', relation)})"
            return atom if value else f"(not {atom})"
        return f"({self.name('value', relation, value)})"

    def precondition(self) -> str:
        """The disjunction over learned modes of (mode predicate and the mode's literals)."""
        branches = []
        for mp in each_mode(self.spec, self.preconditions):
            if not mp.learned:
                continue
            lits = [f"({self.name('mode', mp.mode)})"] + [self.atom(lit.relation, lit.value) for lit in mp.preconditions]
            branches.append("(and " + " ".join(lits) + ")")
        if not branches:
            raise ExportError(f"no mode of action {self.spec.name!r} was learned: there is no precondition to write", field="modes")
        return branches[0] if len(branches) == 1 else "(or " + " ".join(branches) + ")"

    def domain(self) -> str:
        """The PDDL domain text (deterministic)."""
        title = f"{self.spec.name}" + (f" on {quoted(self.object_name)}" if self.object_name else "")
        return "\n".join(
            [
                f"; execplain: learned preconditions of {title}, one branch per qualitative mode.",
                "; The action has no effects: execplain learns when it succeeds, not what it changes.",
                f"(define (domain execplain-{self.action})",
                "  (:requirements :strips :negative-preconditions :disjunctive-preconditions)",
                "  (:predicates " + " ".join(f"({p})" for p in self.predicates) + ")",
                f"  (:action {self.action}",
                "    :parameters ()",
                f"    :precondition {self.precondition()}",
                "    :effect (and))",
                ")",
                "",
            ]
        )


def pddl_domain(spec: ActionSpec, preconditions: Mapping[str, ModePreconditions], object_name: str | None = None) -> str:
    """The PDDL domain text (deterministic)."""
    return PddlWriter(spec, preconditions, object_name).domain()
