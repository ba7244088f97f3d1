"""Precondition verification by clingo on one long-lived grounded program (paper Alg. 2, line 10).

The model program (facts + checker encoding, :mod:`execplain.rules.asp`) is grounded once together with a
query candidate ``cand(0)`` whose state is left open by choice atoms; each distinct qualitative
state is then answered by one ``solve(assumptions=...)`` call and cached, so a batch of candidates
costs one solve per *new* state plus vectorised numpy bookkeeping. A Checker is not thread-safe:
use one per thread (:func:`execplain.reasoning.model.ExecutionModel.checker` does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import clingo
import numpy as np

from execplain.rules.asp import asp_value
from execplain.rules.spec import ActionSpec
from execplain.rules.vocabulary import Condition, Verdict, Violation, literal_key

__all__ = ["Verdict", "BatchVerdict", "Checker", "GroundedQuery", "literal_key"]

SMALL_BATCH = 64  # up to this many candidates, distinct states are found with a Python set

_QUERY = """
cand(0).
{ obs(0,R,V) } :- value(R,V).
{ in_mode(0,M) } :- mode(M).
"""


@dataclass(frozen=True)
class BatchVerdict:
    """Verdicts for n candidates: ``accepted`` (n,), and ``index`` (n,) into ``verdicts``."""

    accepted: np.ndarray
    index: np.ndarray
    verdicts: tuple[Verdict, ...]

    def verdict(self, i: int) -> Verdict:
        return self.verdicts[int(self.index[i])]


class GroundedQuery:
    """A clingo Control grounded once with a program and an open query candidate 0, whose state
    (one value per relation, one mode) is fixed per solve by assumptions. Shared by the checker
    and the repairer; not thread-safe."""

    def __init__(self, spec: ActionSpec, program: str, arguments: list[str]) -> None:
        self.ctl = clingo.Control(["--warn=none", *arguments])
        self.ctl.add("base", [], program + _QUERY)
        self.ctl.ground([("base", [])])
        atoms = self.ctl.symbolic_atoms
        zero = clingo.Number(0)

        def literal(sym: clingo.Symbol) -> int:
            atom = atoms[sym]
            if atom is None:
                raise RuntimeError(f"program lacks atom {sym}")
            return atom.literal

        # obs[j][c]: program literal of obs(0, relation_j, value_c); mode[m]: of in_mode(0, mode_m)
        self._obs = [
            [
                literal(clingo.Function("obs", [zero, clingo.Function(r.name), clingo.Function(asp_value(r, c))]))
                for c in range(len(r.values))
            ]
            for r in spec.relations
        ]
        self._mode = [literal(clingo.Function("in_mode", [zero, clingo.Function(m)])) for m in spec.modes]

    def assumptions(self, state: np.ndarray, mode: int) -> list[int]:
        """Every query atom assumed true or false: the complete qualitative state."""
        out = [lit if c == int(state[j]) else -lit for j, lits in enumerate(self._obs) for c, lit in enumerate(lits)]
        return out + [lit if m == mode else -lit for m, lit in enumerate(self._mode)]


class Checker:
    """A grounded clingo program for one model, answering qualitative states by assumptions."""

    def __init__(self, spec: ActionSpec, program: str) -> None:
        self.spec = spec
        self.solves = 0
        self._query = GroundedQuery(spec, program, [])
        radix = [len(r.values) for r in spec.relations]
        states = math.prod(radix)  # exact: np.prod would wrap past 2**63 and make distinct states share a key
        self._weights = (
            np.asarray([states] + [math.prod(radix[:j]) for j in range(len(radix))], dtype=np.int64)
            if states * len(spec.modes) < 2**63
            else None
        )
        self._cache: dict[int | bytes, Verdict] = {}

    # ---- keys ---------------------------------------------------------------------------
    def keys(self, states: np.ndarray, modes: np.ndarray) -> np.ndarray:
        """One key per qualitative (mode, state) pair: an int64 in mixed radix, or, for a spec
        whose states outnumber int64 (some 63 boolean relations), the row's bytes."""
        if self._weights is not None:
            return modes.astype(np.int64) * self._weights[0] + states.astype(np.int64) @ self._weights[1:]
        rows = np.ascontiguousarray(np.column_stack([modes, states]).astype(np.int32))
        return rows.view(np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))).ravel()

    # ---- solving ------------------------------------------------------------------------
    def _solve(self, state: np.ndarray, mode: int) -> Verdict:
        shown: list[clingo.Symbol] = []
        result = self._query.ctl.solve(
            assumptions=self._query.assumptions(state, mode), on_model=lambda m: shown.extend(m.symbols(shown=True))
        )
        self.solves += 1
        if not result.satisfiable:
            raise RuntimeError("checker program unsatisfiable under a complete state assignment")
        return self._verdict(shown)

    def _verdict(self, shown: list[clingo.Symbol]) -> Verdict:
        observed: dict[str, str] = {}
        actual: dict[str, str] = {}
        violated: list[tuple[str, str]] = []
        satisfied: list[tuple[str, str]] = []
        inconsistent: list[int] = []
        accepted = unlearned = malformed = False
        mode = ""
        for s in shown:
            name, args = s.name, s.arguments
            if name == "obs":
                observed[args[1].name] = args[2].name
            elif name == "violated":
                violated.append((args[1].name, args[2].name))
            elif name == "actual":
                actual[args[1].name] = args[2].name
            elif name == "satisfied":
                satisfied.append((args[1].name, args[2].name))
            elif name == "accepted":
                accepted = True
            elif name == "in_mode":
                mode = args[1].name
            elif name == "unlearned":
                unlearned = True
            elif name == "malformed":
                malformed = True
            elif name == "inconsistent":
                inconsistent.append(args[1].number)
        order = {r: j for j, r in enumerate(self.spec.relation_names)}
        violated.sort(key=lambda rv: order[rv[0]])
        satisfied.sort(key=lambda rv: order[rv[0]])
        return Verdict(
            accepted,
            mode,
            observed,
            tuple(Violation.from_asp(r, v, actual[r]) for r, v in violated),
            tuple(Condition.from_asp(r, v) for r, v in satisfied),
            unlearned,
            malformed,
            tuple(sorted(inconsistent)),
        )

    def check(self, states: np.ndarray, modes: np.ndarray) -> BatchVerdict:
        """Verify n grounded states (n, k) with mode indices (n,); one solve per uncached state."""
        keys = self.keys(states, modes)
        if self._weights is not None and keys.size <= SMALL_BATCH:  # a few candidates: Python's set beats np.unique's sort
            listed = keys.tolist()
            uniq = sorted(set(listed))  # the order np.unique gives
            position = {k: j for j, k in enumerate(uniq)}
            inverse = np.fromiter((position[k] for k in listed), dtype=np.intp, count=len(listed))
            first = [listed.index(k) for k in uniq]
        else:
            uniq_keys, first_rows, inverse = np.unique(keys, return_index=True, return_inverse=True)
            uniq, first = uniq_keys.tolist(), first_rows.tolist()
        verdicts = []
        for key, i in zip(uniq, first):  # one iteration per distinct state (bytes for void keys)
            v = self._cache.get(key)
            if v is None:
                v = self._cache[key] = self._solve(states[i], int(modes[i]))
            verdicts.append(v)
        ok = np.fromiter((v.accepted for v in verdicts), dtype=bool, count=len(verdicts))
        return BatchVerdict(ok[inverse], inverse.reshape(-1), tuple(verdicts))

    def check_one(self, state: np.ndarray, mode: int) -> Verdict:
        """Verify a single grounded state."""
        return self.check(np.asarray(state, dtype=self.spec.code_dtype)[None, :], np.asarray([mode])).verdicts[0]
