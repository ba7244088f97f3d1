"""A direct numpy evaluation of preconditions: the test oracle for clingo's verdicts (never used
by the library itself, which verifies with clingo only)."""

from __future__ import annotations

import numpy as np

from execplain.rules.spec import ActionSpec


def precondition_matrix(spec: ActionSpec, literals) -> tuple[np.ndarray, np.ndarray]:
    """(relation indices, required codes) for a mode's literals."""
    idx = np.asarray([spec.relation_index(l.relation) for l in literals], dtype=int)
    codes = np.asarray([spec.relations[spec.relation_index(l.relation)].code_of(l.value) for l in literals], dtype=int)
    return idx, codes


def oracle_accepts(spec: ActionSpec, literals, states: np.ndarray) -> np.ndarray:
    """True where every literal of the mode holds in the (n, k) grounded states and the state is
    consistent with the spec's axioms (the checker rejects inconsistent states)."""
    idx, codes = precondition_matrix(spec, literals)
    ok = np.ones(states.shape[0], dtype=bool) if idx.size == 0 else (states[:, idx] == codes[None, :]).all(axis=1)
    for axiom in spec.axioms:
        count = sum((states[:, j] == c).astype(int) for j, c in axiom.literals)
        ok &= (count <= 1) if axiom.kind == "at_most_one" else (count >= 1)
    return ok


def oracle_violations(spec: ActionSpec, literals, state: np.ndarray) -> set[str]:
    idx, codes = precondition_matrix(spec, literals)
    return {spec.relations[i].name for i, c in zip(idx, codes) if state[i] != c}
