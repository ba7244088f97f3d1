"""R from sufficient statistics: per mode, per relation value, the counts of successful experiences.

The entropy learner (eq. 1-3) only needs, per mode, the number of experiences, of successes and
how often each relation took each value among the successes. Counts add over batches, so new
experiences update the preconditions exactly in O(new) (:meth:`RelationCounts.add`), and a model
document stores them (``relation_counts``) so that an update needs no old experience.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import ModelFormatError
from .learn import DEFAULT_ENTROPY_THRESHOLD, ModePreconditions, preconditions_from_counts, relation_counts
from .spec import ActionSpec
from .vocabulary import value_to_asp

__all__ = ["RelationCounts"]


@dataclass(frozen=True)
class RelationCounts:
    """Success counts (modes, k, values) per relation value, experiences (modes,) and successes (modes,)."""

    counts: np.ndarray
    n_experiences: np.ndarray
    n_successes: np.ndarray

    @classmethod
    def of(cls, spec: ActionSpec, states: np.ndarray, modes: np.ndarray, success: np.ndarray) -> "RelationCounts":
        """The counts of grounded states S (n, k) with mode indices (n,) and labels (n,)."""
        return cls(*relation_counts(spec, states, modes, success))

    def add(self, other: "RelationCounts") -> "RelationCounts":
        """The counts of both batches (exact: eq. 1 only needs sums)."""
        return RelationCounts(self.counts + other.counts, self.n_experiences + other.n_experiences, self.n_successes + other.n_successes)

    def preconditions(self, spec: ActionSpec, entropy_threshold: float = DEFAULT_ENTROPY_THRESHOLD) -> dict[str, ModePreconditions]:
        """R by eq. (1)-(3), identical to :func:`execplain.rules.learn.learn_preconditions` on the same experiences."""
        return preconditions_from_counts(spec, self.counts, self.n_experiences, self.n_successes, entropy_threshold)

    @classmethod
    def from_preconditions(cls, spec: ActionSpec, pre: Mapping[str, ModePreconditions]) -> "RelationCounts":
        """Recover the counts of a document that predates them: distribution x successes, rounded (exact)."""
        counts, n_exp, n_suc = _zeros(spec)
        for m, mode in enumerate(spec.modes):
            mp = pre.get(mode)
            if mp is None:
                continue
            n_exp[m], n_suc[m] = mp.n_experiences, mp.n_successes
            for st in mp.statistics:
                rel = spec.relations[spec.relation_index(st.relation)]
                for v in range(len(rel.values)):
                    counts[m, spec.relation_index(st.relation), v] = int(
                        round(st.distribution.get(value_to_asp(rel.json_value(v)), 0.0) * mp.n_successes)
                    )
        return cls(counts, n_exp, n_suc)

    def to_json(self, spec: ActionSpec) -> dict[str, Any]:
        return {
            mode: {
                "experiences": int(self.n_experiences[m]),
                "successes": int(self.n_successes[m]),
                "success_counts": {r.name: [int(c) for c in self.counts[m, j, : len(r.values)]] for j, r in enumerate(spec.relations)},
            }
            for m, mode in enumerate(spec.modes)
        }

    @classmethod
    def from_json(cls, spec: ActionSpec, d: Mapping[str, Any]) -> "RelationCounts":
        counts, n_exp, n_suc = _zeros(spec)
        try:
            for m, mode in enumerate(spec.modes):
                row = d[mode]
                n_exp[m], n_suc[m] = int(row["experiences"]), int(row["successes"])
                for j, r in enumerate(spec.relations):
                    values = [int(c) for c in row["success_counts"][r.name]]
                    if len(values) != len(r.values) or min(values) < 0 or sum(values) != n_suc[m]:
                        raise ValueError(
                            f"counts of {r.name!r} in mode {mode!r} must be {len(r.values)} non-negative integers summing to the successes"
                        )
                    counts[m, j, : len(values)] = values
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFormatError(f"invalid relation_counts: {exc}", field="relation_counts") from None
        if (n_suc > n_exp).any():
            raise ModelFormatError("relation_counts: a mode has more successes than experiences", field="relation_counts")
        return cls(counts, n_exp, n_suc)


def _zeros(spec: ActionSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Empty counts (modes, relations, values), experiences (modes,) and successes (modes,)."""
    n_values = max(len(r.values) for r in spec.relations)
    shape = (len(spec.modes), len(spec.relations), n_values)
    return np.zeros(shape, dtype=np.int64), np.zeros(len(spec.modes), dtype=np.int64), np.zeros(len(spec.modes), dtype=np.int64)
