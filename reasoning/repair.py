"""Minimal repairs of a violating qualitative state by clingo optimisation (consistency-based
diagnosis): all smallest sets of relation changes that satisfy the mode and the domain axioms.

Like the checker, the program is grounded once per model and queried by assumptions; each
distinct state's repairs are cached.
"""

from __future__ import annotations

from functools import cache
from importlib import resources

import clingo
import numpy as np

from execplain.rules.spec import ActionSpec
from execplain.rules.vocabulary import Condition

from .verify import GroundedQuery

__all__ = ["Repairer", "repair_encoding"]


@cache
def repair_encoding(version: int = 1) -> str:
    return (resources.files("execplain.rules") / "lp" / f"repair_v{version}.lp").read_text()


class Repairer:
    """All cardinality-minimal repairs of a state, each a tuple of conditions (relation, new value)."""

    def __init__(self, spec: ActionSpec, facts: str) -> None:
        self.spec = spec
        self._query = GroundedQuery(spec, facts + repair_encoding(), ["--opt-mode=optN", "--models=0"])
        self._cache: dict[bytes, tuple[tuple[Condition, ...], ...]] = {}

    def repairs(self, state: np.ndarray, mode: int) -> tuple[tuple[Condition, ...], ...]:
        key = int(mode).to_bytes(4, "little") + np.asarray(state, dtype=np.int32).tobytes()
        if key in self._cache:
            return self._cache[key]
        found: list[tuple[Condition, ...]] = []

        def on_model(m: clingo.Model) -> None:
            if m.optimality_proven:
                found.append(tuple(sorted(Condition.from_asp(s.arguments[0].name, s.arguments[1].name) for s in m.symbols(shown=True))))

        self._query.ctl.solve(assumptions=self._query.assumptions(state, mode), on_model=on_model)
        order = {r: j for j, r in enumerate(self.spec.relation_names)}
        result = tuple(sorted(set(found), key=lambda rep: (len(rep), [order[r] for r, _ in rep])))
        self._cache[key] = result
        return result
