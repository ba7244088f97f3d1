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

from rules.asp import asp_value
from rules.spec import ActionSpec

__all__ = ["Repairer", "repair_encoding"]

_QUERY = """
cand(0).
{ obs(0,R,V) } :- value(R,V).
{ in_mode(0,M) } :- mode(M).
"""


@cache
def repair_encoding(version: int = 1) -> str:
    return (resources.files("rules") / "lp" / f"repair_v{version}.lp").read_text()


class Repairer:
    """All cardinality-minimal repairs of a state, as tuples of (relation, new ASP value)."""

    def __init__(self, spec: ActionSpec, facts: str) -> None:
        self.spec = spec
        self._ctl = clingo.Control(["--warn=none", "--opt-mode=optN", "--models=0"])
        self._ctl.add("base", [], facts + repair_encoding() + _QUERY)
        self._ctl.ground([("base", [])])
        atoms = self._ctl.symbolic_atoms
        zero = clingo.Number(0)

        def literal(sym: clingo.Symbol) -> int:
            atom = atoms[sym]
            if atom is None:
                raise RuntimeError(f"repair program lacks atom {sym}")
            return atom.literal

        self._obs = [[literal(clingo.Function("obs", [zero, clingo.Function(r.name), clingo.Function(asp_value(r, c))]))
                      for c in range(len(r.values))] for r in spec.relations]
        self._mode = [literal(clingo.Function("in_mode", [zero, clingo.Function(m)])) for m in spec.modes]
        self._cache: dict[bytes, tuple[tuple[tuple[str, str], ...], ...]] = {}

    def repairs(self, state: np.ndarray, mode: int) -> tuple[tuple[tuple[str, str], ...], ...]:
        key = bytes([mode]) + np.asarray(state, dtype=np.int8).tobytes()
        if key in self._cache:
            return self._cache[key]
        assumptions = [lit if c == int(state[j]) else -lit for j, lits in enumerate(self._obs) for c, lit in enumerate(lits)]
        assumptions += [lit if m == mode else -lit for m, lit in enumerate(self._mode)]
        found: list[tuple[tuple[str, str], ...]] = []

        def on_model(m: clingo.Model) -> None:
            if m.optimality_proven:
                found.append(tuple(sorted((s.arguments[0].name, s.arguments[1].name) for s in m.symbols(shown=True))))

        self._ctl.solve(assumptions=assumptions, on_model=on_model)
        order = {r: j for j, r in enumerate(self.spec.relation_names)}
        result = tuple(sorted(set(found), key=lambda rep: (len(rep), [order[r] for r, _ in rep])))
        self._cache[key] = result
        return result
