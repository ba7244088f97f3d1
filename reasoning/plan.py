"""What sampling needs of a model that does not depend on the context, computed once per model.

A :class:`Plan` holds F's training data and statistics, the parameters' bounds and dimensions,
guided's per-training-point proposal spread, F's data range and robust steps, and the
candidate centres per (mode, tau) of a free action; one decision then reads arrays from it. It
is built on first use (:attr:`execplain.reasoning.model.ExecutionModel.plan`), so a model loaded only to
be exported never builds one; it is read-only after construction and safe to share between
threads (its caches are filled with values that do not depend on who fills them).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from execplain.rules.errors import SamplingError
from execplain.rules.relations import environment, ground

from .compiled import ContextGrounding, compile_grounding
from .features import invert_features, jacobian_at, parameter_length_scales
from .ranking import data_range, robust_steps

__all__ = ["Plan", "SPREAD_MIN", "SPREAD_MAX"]

SPREAD_MIN, SPREAD_MAX = 0.25, 1.0  # guided spread in length scales: certain F -> 1/4, uncertain F -> 1


class Plan:
    """One model's context-free sampling data (see the module docstring)."""

    def __init__(self, model: Any, *, compiled: bool = True) -> None:  # model: a reasoning.grounding.ModelView (which refers to Plan)
        spec = model.spec
        sm = self.success_model = model.success_model
        self.severity_model = getattr(model, "severity_model", None)  # S (None: the model saw no severe failure)
        self.spec = spec
        self.X = sm.X
        self.n_train = int(sm.X.shape[0])
        self.train_mean, self.train_std = sm.train_mean, sm.train_std
        self.train_modes = model.train_modes
        self.mixed = spec.mixed  # F's features are expressions over the parameters: propose parameters, ask F at g(c, P)
        self.cdims = list(spec.constraint_dims)
        self.fdims = list(spec.free_dims)  # F's features that move with the parameters
        self.pdims = [] if self.mixed else list(spec.parameter_dims)
        self.p = len(spec.parameters)
        # the parameters' columns of F's features as a slice where they are contiguous (a view, not a copy)
        pd = self.pdims
        self.pcols: slice | list[int] = slice(pd[0], pd[-1] + 1) if pd and pd == list(range(pd[0], pd[-1] + 1)) else pd
        self.names = spec.parameter_names
        self.low = np.asarray([q.low for q in spec.parameters], dtype=float)
        self.high = np.asarray([q.high for q in spec.parameters], dtype=float)
        self.width = self.high - self.low
        # guided's proposal sd per training point: sigma_j(x_hat) = l_j clip(std_GP(x_hat) / sqrt(C), 1/4, 1), at most width / 4
        self.relative_spread = rel = np.clip(sm.train_std / np.sqrt(sm.constant), SPREAD_MIN, SPREAD_MAX)
        if self.mixed:  # l_j per parameter depends on the context (the chain rule): computed per proposal
            self._spread = np.zeros((self.n_train, 0))
            fwidth = np.asarray(
                [self.width[self.names.index(spec.features[d].parameter)] if spec.features[d].parameter else np.inf for d in self.fdims]
            )
            self.data_range = data_range(sm, self.fdims, fwidth)
            self.data_names: tuple[str, ...] = tuple(spec.features[d].name for d in self.fdims)
        else:
            self._spread = np.minimum(rel[:, None] * sm.length_scale[self.pdims][None, :], self.width[None, :] / 4.0)
            self.data_range = data_range(sm, self.pdims, self.width)
            self.data_names = spec.parameter_names
        # the same range per feature of F (unbounded elsewhere): guided's stencil counts F's prior beyond it
        dims = self.fdims if self.mixed else self.pdims
        self.data_box: tuple[np.ndarray, np.ndarray] | None = None
        if self.data_range is not None:
            lo, hi = np.full(sm.X.shape[1], -np.inf), np.full(sm.X.shape[1], np.inf)
            lo[dims], hi[dims] = self.data_range
            self.data_box = (lo, hi)
        # the relation grounding as one function per context (reasoning.compiled; None: the plain path)
        self._compiled = compiled
        self._bind = compile_grounding(spec) if compiled else None
        self._binds: dict[tuple[int, ...], Any] = {}
        self.context_free = spec.mode is None and not self.cdims and not self.mixed  # one mode, nothing fixed by the context
        self._steps: dict[tuple[float, bool], np.ndarray] = {}
        self._centres: dict[tuple[int, float], np.ndarray] = {}
        self._proposals: dict[tuple[Any, int], Any] = {}

    def grounding(self, context: Mapping[str, np.ndarray], relations: tuple[int, ...] | None = None) -> ContextGrounding:
        """S = r(E) for parameter rows (n, p) in one parsed context, or only the columns of
        ``relations`` (indices, in that order): the compiled function (built once per relation
        subset), or the plain :func:`execplain.rules.relations.ground` (the same codes)."""
        bind = self._bind
        if relations is not None and self._compiled:
            bind = self._binds.get(relations)
            if bind is None and len(self._binds) < 256:
                bind = self._binds[relations] = compile_grounding(self.spec, relations)
        if bind is not None:
            return bind(context)
        spec = self.spec
        cols = None if relations is None else list(relations)
        return lambda P: (
            ground(spec, environment(spec, context, P)) if cols is None else ground(spec, environment(spec, context, P))[:, cols]
        )

    def proposal_spread(self, centres: np.ndarray) -> np.ndarray:
        """guided's proposal standard deviation (len(centres), p) in the parameters' own units
        (:func:`execplain.reasoning.sample.proposal_spread`)."""
        return self._spread[centres]

    def proposal(self, sampler: Any, mode: int, constraint: np.ndarray | None) -> Any:
        """``sampler``'s :class:`execplain.reasoning.samplers.Proposal` for a context in ``mode`` (with
        constraint c), built once per (sampler, mode) where the context does not change it."""
        if not self.context_free:
            return sampler.proposal(self, self.centres(mode, constraint, sampler.tau))
        key = (sampler, mode)
        out = self._proposals.get(key)
        if out is None:
            out = sampler.proposal(self, self.centres(mode, None, sampler.tau))
            for a in (out.centres, out.spread):  # shared by every call: read-only
                a.flags.writeable = False
            if len(self._proposals) < 64:
                self._proposals[key] = out
        return out

    def parameter_proposal(self, sampler: Any, mode: int, constraint: np.ndarray | None, context: Mapping[str, np.ndarray]) -> Any:
        """``sampler``'s proposal in parameter space for one context of a spec with mixed
        features: each centre x_hat becomes the parameters whose features in this context equal
        x_hat's (:func:`execplain.reasoning.features.invert_features`), with F's length scale per
        parameter from the chain rule (:func:`execplain.reasoning.features.parameter_length_scales`)."""
        centres = self.centres(mode, constraint, sampler.tau)
        P_hat = invert_features(self.spec, context, self.X[centres], self.low, self.high)
        J = jacobian_at(self.spec, context, P_hat)
        return sampler.parameter_proposal(self, centres, P_hat, J, parameter_length_scales(self.success_model.length_scale, J))

    def robust_steps(self, step: float, within_data: bool = True) -> np.ndarray:
        """:func:`execplain.reasoning.ranking.robust_steps` for this model, per step (computed once);
        ``within_data``: each step at most a quarter of the range the robot tried."""
        key = (step, within_data)
        out = self._steps.get(key)
        if out is None:
            rng = self.data_range if within_data and not self.mixed else None
            out = self._steps[key] = robust_steps(
                self.success_model, self.width, self.pdims, step, None if rng is None else rng[1] - rng[0]
            )
        return out

    def centres(self, mode: int, constraint: np.ndarray | None, tau: float, k: int | None = None) -> np.ndarray:
        """Indices of the training points Algorithm 2 may pick as x_hat: F > tau, preferably of the
        context's mode (points across a mode boundary follow the other mode's rules), and the k
        nearest to c in constraint space for a constrained action (cached per (mode, tau) for a free one)."""
        free = constraint is None or not self.cdims
        if free and (hit := self._centres.get((mode, tau))) is not None:
            return hit
        good = self.train_mean > tau
        if not good.any():
            raise SamplingError(
                f"no training point has predicted success above tau={tau:g} (highest is {self.train_mean.max():.3f}); lower tau"
            )
        same_mode = good & (self.train_modes == mode)
        eligible = np.flatnonzero(same_mode if same_mode.any() else good)
        if free:
            if len(self._centres) < 64:
                self._centres[(mode, tau)] = eligible
            return eligible
        k = k or max(3, int(round(0.1 * self.n_train)))  # the authors used 10% of the training set
        d = np.linalg.norm(self.X[eligible][:, self.cdims] - np.asarray(constraint)[None, :], axis=1)
        return eligible[np.argsort(d, kind="stable")[: min(k, eligible.size)]]

    def __repr__(self) -> str:
        return f"Plan({self.spec.name!r}, n_train={self.n_train})"
