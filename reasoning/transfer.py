"""Transfer of execution models to objects never seen (Mitrevski, Ploeger, Lakemeyer, IROS 2021).

Candidates are the models of the same action learned for other objects whose ontology class is
related to the new object's (Wu-Palmer similarity of at least ``min_similarity``: ancestors,
siblings, children and close cousins). Each is scored

    score = similarity x E[Beta(1 + successes, 1 + failures)] x suitability

where the Beta posterior counts the outcomes of executions on the new object with that
candidate's model, and ``suitability`` is the candidate's previous record as a source: the Beta
mean over its transfers to *other* objects (0.5 without any). The best candidate's model is
used as it is (R and F; object-relative parameters move it across sizes); no model is learned
for the new object until it has ``min_own`` experiences of its own.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from execplain.rules.errors import ExecplainError, InputError
from execplain.rules.names import check_name
from execplain.rules.ontology import Ontology, OntologyError, load_ontology

from .model import ExecutionModel, learn_model

__all__ = [
    "Candidate",
    "TransferError",
    "score_candidates",
    "transfer_model",
    "transfer_section",
    "own_model",
    "DEFAULT_MIN_SIMILARITY",
    "DEFAULT_MIN_OWN",
    "PRIOR",
]

DEFAULT_MIN_SIMILARITY = 0.5
DEFAULT_MIN_OWN = 50  # own experiences (with a success) after which the object's own model replaces the transfer
PRIOR = (1.0, 1.0)  # Beta prior of a transfer's success: uniform


class TransferError(ExecplainError):
    """No model can be transferred to the object (no related class has a model of the action)."""


@dataclass(frozen=True)
class Candidate:
    """A source model considered for the new object, with every factor of its score."""

    object: str
    class_name: str
    model: str  # the model's id (store version or file name)
    relation: str
    similarity: float
    successes: int
    failures: int
    expected_success: float
    suitability: float
    score: float

    def to_json(self) -> dict[str, Any]:
        return {
            "object": self.object,
            "class": self.class_name,
            "model": self.model,
            "relation": self.relation,
            "similarity": round(self.similarity, 6),
            "beta": {
                "alpha": PRIOR[0] + self.successes,
                "beta": PRIOR[1] + self.failures,
                "successes": self.successes,
                "failures": self.failures,
                "mean": round(self.expected_success, 6),
            },
            "suitability": round(self.suitability, 6),
            "score": round(self.score, 6),
        }

    def words(self) -> str:
        return (
            f"{self.object} ({self.class_name}, {self.relation}): score {self.score:.3f} = similarity {self.similarity:.3f}"
            f" x expected transfer success {self.expected_success:.3f} (Beta({PRIOR[0] + self.successes:g}, {PRIOR[1] + self.failures:g}):"
            f" {self.successes} successes, {self.failures} failures on the new object) x suitability {self.suitability:.3f}"
        )


def _counts(table: Mapping[str, Any] | None, key: str) -> tuple[int, int]:
    value = (table or {}).get(key, (0, 0))
    s, f = (value["successes"], value["failures"]) if isinstance(value, Mapping) else value
    if isinstance(s, bool) or isinstance(f, bool) or not isinstance(s, int) or not isinstance(f, int) or s < 0 or f < 0:
        raise InputError(f"outcome counts must be two non-negative integers, got {value!r}", field=f"outcomes.{key}")
    return s, f


def score_candidates(
    ontology: Ontology,
    target_object: str,
    sources: Mapping[str, str],
    *,
    outcomes: Mapping[str, Any] | None = None,
    history: Mapping[str, Any] | None = None,
    min_similarity: float = DEFAULT_MIN_SIMILARITY,
) -> list[Candidate]:
    """Score the source objects (object -> model id) for ``target_object``, best first (ties by name).

    ``outcomes[source]`` = (successes, failures) of executions on the target with that source's
    model; ``history[source]`` = the same over its transfers to other objects (-> suitability)."""
    target = ontology.classify(target_object)
    rows = []
    for obj in sorted(sources):
        if obj == target_object:
            continue
        try:
            cls = ontology.classify(obj)
        except OntologyError:
            continue  # a model of an object the ontology does not know cannot be related to anything
        rows.append((obj, cls, ontology.similarity(target, cls)))
    rows = [r for r in rows if r[2] >= min_similarity]
    if not rows:
        return []
    sim = np.array([r[2] for r in rows])
    own = np.array([_counts(outcomes, r[0]) for r in rows], dtype=float).reshape(-1, 2)
    past = np.array([_counts(history, r[0]) for r in rows], dtype=float).reshape(-1, 2)
    expected = (PRIOR[0] + own[:, 0]) / (PRIOR[0] + PRIOR[1] + own.sum(axis=1))
    suitability = (PRIOR[0] + past[:, 0]) / (PRIOR[0] + PRIOR[1] + past.sum(axis=1))
    score = sim * expected * suitability
    order = sorted(range(len(rows)), key=lambda i: (-score[i], rows[i][0]))
    return [
        Candidate(
            rows[i][0],
            rows[i][1],
            sources[rows[i][0]],
            ontology.relation(target, rows[i][1]),
            float(sim[i]),
            int(own[i, 0]),
            int(own[i, 1]),
            float(expected[i]),
            float(suitability[i]),
            float(score[i]),
        )
        for i in order
    ]


def _explain(action: str, target_object: str, target_class: str, ranked: Sequence[Candidate]) -> str:
    best = ranked[0]
    text = (
        f"No model of {action!r} has been learned for {target_object!r} ({target_class}); the model of {best.object!r} is"
        f" transferred, the best of {len(ranked)} candidate(s): {best.words()}."
    )
    if len(ranked) > 1:
        text += " Also considered: " + "; ".join(c.words() for c in ranked[1:]) + "."
    return text


def _source_record(path: str) -> dict[str, str]:
    """An ontology file as a model records it: its name and content hash (provenance that does not
    reveal the server's directories; the hash tells two files of one name apart)."""
    p = Path(path)
    digest = hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else ""
    return {"file": p.name, "sha256": digest}


def transfer_model(
    action: str,
    target_object: str,
    models: Mapping[str, ExecutionModel] | Sequence[ExecutionModel],
    *,
    ontology: Ontology | None = None,
    outcomes: Mapping[str, Any] | None = None,
    history: Mapping[str, Any] | None = None,
    min_similarity: float = DEFAULT_MIN_SIMILARITY,
) -> ExecutionModel:
    """The model of the best-scoring related object, for ``target_object``; its ``metadata["transfer"]``
    names the source (object, model, similarity) and every candidate's score, with an explanation.

    ``models`` maps a model id to a model (a sequence is keyed by each model's object); only models
    of ``action`` with an object count. Raises TransferError when no candidate is related enough."""
    check_name(target_object, "object")  # it becomes the new model's object name
    onto = ontology or load_ontology()
    items = list(models.items()) if isinstance(models, Mapping) else [(str(m.object_name), m) for m in models]
    by_object: dict[str, tuple[str, ExecutionModel]] = {}
    for model_id, m in items:
        if m.spec.name == action and m.object_name:
            by_object.setdefault(m.object_name, (str(model_id), m))  # the first model of each object
    target_class = onto.classify(target_object)
    ranked = score_candidates(
        onto,
        target_object,
        {o: mid for o, (mid, _) in by_object.items()},
        outcomes=outcomes,
        history=history,
        min_similarity=min_similarity,
    )
    if not ranked:
        known = ", ".join(sorted(by_object)) or "none"
        raise TransferError(
            f"no model of action {action!r} belongs to an object related to {target_object!r} ({target_class});"
            f" models of: {known} (minimum Wu-Palmer similarity {min_similarity:g})",
            field="object",
        )
    best = ranked[0]
    source = by_object[best.object][1]
    # the source's own metadata (its scenario, evaluation, source file) describes the source, not
    # the target: it is kept under transfer.source, so nothing reads as the target's own
    source_section: dict[str, Any] = {
        "object": best.object,
        "class": best.class_name,
        "model": best.model,
        "n_experiences": int(source.success_model.X.shape[0]),
        "metadata": {k: v for k, v in source.metadata.items() if k != "transfer"},
    }
    section = {
        "target": {"object": target_object, "class": target_class},
        "source": source_section,
        "similarity": round(best.similarity, 6),
        "score_rule": "similarity x E[Beta(1 + successes, 1 + failures)] x suitability",
        "candidates": [c.to_json() for c in ranked],
        "ontology": [_source_record(path) for path in onto.sources],
        "replaced_by_own_model": False,
        "explanation": _explain(action, target_object, target_class, ranked),
    }
    metadata = {"transfer": section}
    return ExecutionModel(
        source.spec,
        source.preconditions,
        source.success_model,
        object_name=target_object,
        entropy_threshold=source.entropy_threshold,
        train_modes=source.train_modes,
        metadata=metadata,
    )


def transfer_section(model: ExecutionModel) -> dict[str, Any] | None:
    """The model's transfer provenance, or None for a model learned from its own object's experiences."""
    section = model.metadata.get("transfer")
    return dict(section) if isinstance(section, Mapping) else None


def own_model(
    spec: Any,
    target_object: str,
    experiences: Sequence[Mapping[str, Any]],
    *,
    previous: Mapping[str, Any] | None = None,
    min_own: int = DEFAULT_MIN_OWN,
    **learn_kwargs: Any,
) -> ExecutionModel | None:
    """The object's own model once it has ``min_own`` experiences with a success, else None;
    ``previous`` (a transfer section) is recorded as the transfer it replaces."""
    mine = [e for e in experiences if e.get("object") == target_object]
    if len(mine) < min_own or not any(bool(e.get("success")) for e in mine):
        return None
    model = learn_model(spec, mine, object_name=target_object, **learn_kwargs)
    if previous is not None:
        replaced = {"object": previous.get("source", {}).get("object"), "model": previous.get("source", {}).get("model")}
        model.metadata["transfer"] = {
            **dict(previous),
            "replaced_by_own_model": True,
            "replaced": replaced,
            "explanation": (
                f"{target_object!r} now has {len(mine)} experiences of its own (at least {min_own}); its own model,"
                f" learned from them, replaces the model transferred from {replaced['object']!r}."
            ),
        }
    return model
