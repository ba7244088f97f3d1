"""Lifelong learning (paper Sec. IV-C): a new model version from an old one plus new experiences.

R: the per-mode relation counts add up (rules.counts), so the preconditions are exactly those a
full relearn would give. F: an exact GP takes the new points at its hyperparameters (one
Cholesky; it turns sparse when it outgrows EXACT_MAX), a sparse GP adds them to its sufficient
statistics in O(new m^2). Before that the old F predicts the new batch: a Brier score clearly
worse than the model's reference (held-out check for sparse F, leave-one-out for exact F) is
reported as hyperparameter drift, and with ``refit="auto"`` an exact F (which holds its data) is
refitted; a sparse F cannot be (the old experiences are not in it), so the report asks for a
full ``learn``, as the service's scheduled refit does. Versions never change: a new one names its
parent and what it learned from in ``metadata["lineage"]``. The severity model S takes the new
points as F does (at its hyperparameters); a parent without S that meets its first severe
failures gets an S fitted to the new experiences (the parent's own labels are not in it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Literal

import numpy as np

from execplain.rules.counts import RelationCounts
from execplain.rules.errors import InputError, LearningError
from execplain.rules.experiences import parse_experiences
from execplain.rules.relations import environment, features, ground, ground_mode

from .model import ExecutionModel
from .severity import fit_severity_model
from .sparse import EXACT_MAX, SparseSuccessModel, brier_score, fit_sparse_success_model, sparse_at
from .success import SuccessModel, fit_success_model, lower_solve

__all__ = ["update_model", "drift_check", "reference_brier", "GROWTH_FACTOR", "Refit"]

Refit = Literal["auto", "never", "always"]
GROWTH_FACTOR = 2.0  # data grown by this factor since the hyperparameters were fitted: a refit is due
DRIFT_MARGIN = 0.01  # Brier points above the reference (plus 3 standard errors) that count as drift


def reference_brier(sm: SuccessModel | SparseSuccessModel) -> tuple[float, str]:
    """The Brier score F is expected to reach on new data: held-out check (sparse) or leave-one-out (exact)."""
    if isinstance(sm, SparseSuccessModel):
        return float(sm.fit_info.get("check_brier", np.nan)), "held-out check subset"
    # LOO mean: y_i - alpha_i / [K^-1]_ii (Rasmussen & Williams eq. 5.12), from the cached factor
    Linv = lower_solve(sm._L, np.eye(sm.X.shape[0]))  # type: ignore[attr-defined]
    kinv_diag = np.einsum("ij,ij->j", Linv, Linv)
    loo = sm.y - sm._alpha / kinv_diag  # type: ignore[attr-defined]
    return brier_score(loo, sm.y), "leave-one-out"


def drift_check(sm: SuccessModel | SparseSuccessModel, X: np.ndarray, y: np.ndarray) -> dict[str, Any]:
    """Does the old F predict the new batch (X, y) about as well as it predicts its own data?"""
    err = (np.clip(sm.predict_mean(X), 0.0, 1.0) - y) ** 2
    batch = float(err.mean())
    ref, how = reference_brier(sm)
    se = float(err.std() / np.sqrt(err.size)) if err.size > 1 else 0.0
    threshold = ref + DRIFT_MARGIN + 3.0 * se
    return {
        "batch_brier": batch,
        "reference_brier": ref,
        "reference": how,
        "threshold": threshold,
        "drift": bool(np.isfinite(ref) and batch > threshold),
    }


def update_model(
    model: ExecutionModel,
    experiences: Sequence[Mapping[str, Any]],
    *,
    refit: Refit = "auto",
    parent: str | None = None,
    source: Mapping[str, Any] | None = None,
    random_state: int = 0,
    max_exact: int = EXACT_MAX,
    growth_factor: float = GROWTH_FACTOR,
) -> ExecutionModel:
    """A new version of ``model`` learned from its own statistics plus ``experiences``; the old is untouched.

    ``parent`` (an id or path) and ``source`` (e.g. experience id ranges) are recorded in
    ``metadata["lineage"]``; ``metadata["update"]`` reports the drift check, whether a refit was
    done or is due (data grown by ``growth_factor`` since the hyperparameters were fitted)."""
    if refit not in ("auto", "never", "always"):
        raise InputError(f"refit must be auto, never or always, got {refit!r}", field="refit")
    spec = model.spec
    data = parse_experiences(spec, experiences, object_name=model.object_name)
    if len(data) == 0:
        raise LearningError(
            f"no new experiences of action {spec.name!r}" + (f" and object {model.object_name!r}" if model.object_name else ""),
            field="experiences",
        )
    env = environment(spec, data.context, data.parameters)
    states, modes = ground(spec, env), ground_mode(spec, env)
    X_new, y_new = features(spec, env), data.success.astype(float)
    counts = model.relation_counts.add(RelationCounts.of(spec, states, modes, data.success))
    pre = counts.preconditions(spec, model.entropy_threshold)

    old = model.success_model
    lineage_old = dict(model.metadata.get("lineage") or {})
    n_at_fit = int(
        lineage_old.get("n_at_hyperparameter_fit")
        or (old.fit_info.get("n_at_hyperparameter_fit") if isinstance(old, SparseSuccessModel) else 0)
        or old.n_train
    )
    drift = drift_check(old, X_new, y_new)
    n_total = old.n_train + len(data)
    want_refit = refit == "always" or (refit == "auto" and drift["drift"])
    refitted = False
    if isinstance(old, SuccessModel):
        X_all, y_all = np.concatenate([old.X, X_new]), np.concatenate([old.y, y_new])
        modes_all = np.concatenate([model.train_modes, modes.astype(model.spec.code_dtype)])
        if n_total <= max_exact:
            success: SuccessModel | SparseSuccessModel = (
                fit_success_model(X_all, y_all, noise=None if old.noise_learned else old.noise, random_state=random_state)
                if want_refit
                else old.add(X_new, y_new)
            )
            train_modes = modes_all
        elif want_refit:
            success, idx = fit_sparse_success_model(X_all, y_all, noise=None if old.noise_learned else old.noise, random_state=random_state)
            train_modes = modes_all[idx]
        else:
            ref, _ = reference_brier(old)
            success, idx = sparse_at(
                X_all,
                y_all,
                old,
                random_state=random_state,
                fit_info={"check_brier": ref, "n_at_hyperparameter_fit": n_at_fit, "converted_from": "exact"},
            )
            train_modes = modes_all[idx]
        refitted = want_refit
    else:
        success, train_modes = old.add(X_new, y_new), model.train_modes
    if refitted:
        n_at_fit = n_total
    severe_new = np.asarray([s == "severe" for s in data.severity], dtype=float)
    severity, severity_note = model.severity_model, "unchanged"
    if severity is not None:
        severity, severity_note = severity.add(X_new, severe_new), "conditioned on the new experiences"
    elif severe_new.any():
        severity = fit_severity_model(X_new, severe_new, random_state=random_state, max_exact=max_exact)
        severity_note = "fitted to the new experiences (the parent had no severity model)"
    update = {
        **drift,
        "new_experiences": len(data),
        "n_experiences": n_total,
        "kind": success.kind,
        "refit": refitted,
        "refit_needed": bool(drift["drift"] and not refitted),
        "refit_due": bool(not refitted and n_total >= growth_factor * n_at_fit),
        "n_at_hyperparameter_fit": n_at_fit,
        "severity_model": severity_note,
    }
    lineage = {
        "parent": parent,
        "parent_n_experiences": old.n_train,
        "n_at_hyperparameter_fit": n_at_fit,
        "updates": int(lineage_old.get("updates", 0)) + 1,
        "source": dict(source or {}),
    }
    metadata = {k: v for k, v in model.metadata.items() if k not in ("lineage", "update", "evaluation")}
    metadata.update(lineage=lineage, update=update)
    return ExecutionModel(
        spec,
        pre,
        success,
        object_name=model.object_name,
        entropy_threshold=model.entropy_threshold,
        train_modes=train_modes,
        metadata=metadata,
        relation_counts=counts,
        severity_model=severity,
    )
