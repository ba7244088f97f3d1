"""The entropy precondition learner of the paper, eq. (1)-(3), run once per qualitative mode.

For the successful experiences S+ of a mode, each relation column j gets the distribution of its
values (eq. 1) and its entropy H(S_j+) in bits (eq. 2); the column is a precondition iff
H < delta, with value r* = argmax_q P(S_j+ = P_q) (eq. 3).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import LearningError
from .spec import ActionSpec
from .vocabulary import Condition, value_to_asp

__all__ = [
    "Literal",
    "RelationStatistics",
    "ModePreconditions",
    "learn_preconditions",
    "relation_counts",
    "preconditions_from_counts",
    "each_mode",
    "DEFAULT_ENTROPY_THRESHOLD",
]

DEFAULT_ENTROPY_THRESHOLD = 0.1


@dataclass(frozen=True)
class Literal:
    """A precondition: ``relation`` must take ``value`` (a bool, or an ordinal value name)."""

    relation: str
    value: bool | str
    probability: float
    entropy: float
    support: int

    @property
    def condition(self) -> Condition:
        """The literal without its statistics."""
        return Condition(self.relation, self.value)

    def asp_value(self) -> str:
        return value_to_asp(self.value)

    def to_json(self) -> dict[str, Any]:
        return {
            "relation": self.relation,
            "value": self.value,
            "probability": self.probability,
            "entropy": self.entropy,
            "support": self.support,
        }


@dataclass(frozen=True)
class RelationStatistics:
    """Eq. (1)-(2) for one relation in one mode: value distribution and entropy over S+."""

    relation: str
    distribution: dict[str, float]
    entropy: float


@dataclass(frozen=True)
class ModePreconditions:
    """R_i of one mode: the learned literals plus the statistics of every relation."""

    mode: str
    n_experiences: int
    n_successes: int
    preconditions: tuple[Literal, ...]
    statistics: tuple[RelationStatistics, ...]

    @property
    def learned(self) -> bool:
        return self.n_successes > 0


def each_mode(spec: ActionSpec, preconditions: Mapping[str, ModePreconditions]) -> Iterator[ModePreconditions]:
    """R_i for every mode of the spec, in the spec's order; a mode without an entry comes as
    an empty, unlearned one (check ``.learned``). The one loop the ASP, PDDL, text and JSON
    writers share."""
    for mode in spec.modes:
        mp = preconditions.get(mode)
        yield mp if mp is not None else ModePreconditions(mode, 0, 0, (), ())


def _entropy(p: np.ndarray) -> np.ndarray:
    """Entropy in bits along the last axis, with 0 log 0 = 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(p > 0, -p * np.log2(np.where(p > 0, p, 1.0)), 0.0)
    return terms.sum(axis=-1) + 0.0


def relation_counts(
    spec: ActionSpec, states: np.ndarray, modes: np.ndarray, success: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The sufficient statistics of eq. (1) per mode: success counts (modes, k, values) of each
    relation value, experiences (modes,) and successes (modes,). Counts add over batches."""
    n_modes, k = len(spec.modes), len(spec.relations)
    n_values = max(len(r.values) for r in spec.relations)
    modes = np.asarray(modes, dtype=np.int64)
    success = np.asarray(success, dtype=bool)
    pos = np.asarray(states, dtype=np.int64)[success]
    flat = (modes[success][:, None] * k + np.arange(k)[None, :]) * n_values + pos
    counts = np.bincount(flat.ravel(), minlength=n_modes * k * n_values).reshape(n_modes, k, n_values)
    return counts, np.bincount(modes, minlength=n_modes), np.bincount(modes[success], minlength=n_modes)


def preconditions_from_counts(
    spec: ActionSpec,
    counts: np.ndarray,
    n_experiences: np.ndarray,
    n_successes: np.ndarray,
    entropy_threshold: float = DEFAULT_ENTROPY_THRESHOLD,
) -> dict[str, ModePreconditions]:
    """Eq. (1)-(3) per mode from :func:`relation_counts` (the same R as from the states themselves).

    Raises LearningError when there are no experiences, no successes at all, or a mode that was
    tried but never succeeded; modes never tried are kept with ``learned == False``."""
    if not (0.0 < entropy_threshold):
        raise LearningError(f"must be positive, got {entropy_threshold!r}", field="entropy_threshold")
    n = int(np.sum(n_experiences))
    if n == 0:
        raise LearningError(f"no experiences of action {spec.name!r} to learn from")
    if not int(np.sum(n_successes)):
        raise LearningError(f"all {n} experiences of action {spec.name!r} are failures; preconditions are learned from successes")
    out: dict[str, ModePreconditions] = {}
    for m, mode in enumerate(spec.modes):
        l, tried = int(n_successes[m]), int(n_experiences[m])
        if tried and l == 0:
            raise LearningError(f"mode {mode!r} of action {spec.name!r} has {tried} experiences and no success", field=f"modes.{mode}")
        if l == 0:
            out[mode] = ModePreconditions(mode, 0, 0, (), ())
            continue
        prob = counts[m] / l  # eq. (1) for all relations at once
        entropy = _entropy(prob)  # eq. (2)
        best = prob.argmax(axis=1)  # eq. (3)
        literals, stats = [], []
        for j, rel in enumerate(spec.relations):
            dist = {value_to_asp(rel.json_value(v)): float(prob[j, v]) for v in range(len(rel.values))}
            stats.append(RelationStatistics(rel.name, dist, float(entropy[j])))
            if entropy[j] < entropy_threshold:
                literals.append(
                    Literal(rel.name, rel.json_value(int(best[j])), float(prob[j, best[j]]), float(entropy[j]), int(counts[m, j, best[j]]))
                )
        out[mode] = ModePreconditions(mode, tried, l, tuple(literals), tuple(stats))
    return out


def learn_preconditions(
    spec: ActionSpec, states: np.ndarray, modes: np.ndarray, success: np.ndarray, entropy_threshold: float = DEFAULT_ENTROPY_THRESHOLD
) -> dict[str, ModePreconditions]:
    """Learn R = {R_1..R_m} from grounded states S (n, k), mode indices (n,) and labels (n,).

    Raises LearningError when there are no experiences, no successes at all, or a mode that was
    tried but never succeeded; modes never tried are kept with ``learned == False``.
    """
    if not (0.0 < entropy_threshold):
        raise LearningError(f"must be positive, got {entropy_threshold!r}", field="entropy_threshold")
    if states.shape[0] == 0:
        raise LearningError(f"no experiences of action {spec.name!r} to learn from")
    return preconditions_from_counts(spec, *relation_counts(spec, states, modes, success), entropy_threshold)
