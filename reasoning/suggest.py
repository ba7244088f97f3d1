"""The next parameters a robot should try to learn most, safely: active acquisition on a model.

Candidates are drawn around the model's experiences (F's training points, spread by a half of
F's length scale, capped at a quarter of the parameter's range) and a quarter uniformly within
the bounds; the constrained dimensions are fixed to the context's constraints. They are ranked
by :mod:`execplain.reasoning.acquire` (default GP-UCB) among those the severity GP predicts safe; the
severity GP shares F's kernel hyperparameters and is conditioned on the severe labels of the
model's experiences. Each suggestion says why in words, with R's verdict beside it. For count > 1
the batch is greedy by the criterion with F conditioned on fantasised outcomes at the earlier picks
(:func:`execplain.reasoning.acquire.select_batch`), so that the suggestions do not all cluster at one spot.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from execplain.rules.errors import InputError
from execplain.rules.experiences import parse_context
from execplain.rules.relations import environment, features

from .acquire import AcquisitionModels, AcquisitionSettings, condition, ranking_model, score_candidates, select, select_batch, why
from .features import invert_features, jacobian_at, parameter_length_scales
from .sample import check_seed
from .success import SuccessModel

if TYPE_CHECKING:
    from .model import ExecutionModel

__all__ = ["Suggestion", "SuggestResult", "suggest_parameters", "local_candidates", "MAX_SUGGESTIONS", "BATCHES"]

MAX_SUGGESTIONS = 100
BATCHES: tuple[str, ...] = ("believer", "top")  # count > 1: greedy kriging believer (default), or the top count by the criterion
UNIFORM_SHARE = 0.25


@dataclass(frozen=True)
class Suggestion:
    """One parameterisation to execute next, F and the severe risk there, R's verdict and why."""

    parameters: dict[str, float]
    mode: str
    success_mean: float
    success_std: float
    severe_risk: float
    severe_risk_std: float
    safe: bool
    accepted: bool | None
    violated: tuple[str, ...]
    reason: str

    def to_json(self) -> dict[str, Any]:
        return {
            "parameters": self.parameters,
            "mode": self.mode,
            "success_mean": self.success_mean,
            "success_std": self.success_std,
            "severe_risk": self.severe_risk,
            "severe_risk_std": self.severe_risk_std,
            "safe": self.safe,
            "accepted": self.accepted,
            "violated": list(self.violated),
            "reason": self.reason,
        }


@dataclass(frozen=True)
class SuggestResult:
    """The suggestions, best first, and what they were chosen from."""

    suggestions: list[Suggestion]
    candidates: int
    safe_candidates: int
    severe_labels: int
    settings: AcquisitionSettings
    batch: str = "believer"


def local_candidates(
    X: np.ndarray, length_scale: np.ndarray, low: np.ndarray, high: np.ndarray, pdims: list[int], rng: np.random.Generator, n: int
) -> np.ndarray:
    """n parameter vectors (n, p): around random rows of X (features, (m, w)) by N(0, l/2) in the
    parameter dimensions pdims (capped at a quarter of the range), a share uniform in [low, high]."""
    n_uniform = int(round(UNIFORM_SHARE * n))
    n_local = n - n_uniform
    width = high - low
    sd = np.minimum(length_scale[pdims] / 2.0, width / 4.0)
    centres = X[rng.integers(0, X.shape[0], n_local)][:, pdims]
    local = centres + rng.standard_normal((n_local, len(pdims))) * sd
    uniform = low + rng.random((n_uniform, len(pdims))) * width
    return np.clip(np.concatenate([local, uniform]), low, high)


def suggest_parameters(
    model: "ExecutionModel",
    context: Mapping[str, Any],
    *,
    count: int = 1,
    severe: np.ndarray | None = None,
    settings: AcquisitionSettings | None = None,
    seed: int | None = 0,
    batch: str = "believer",
) -> SuggestResult:
    """The ``count`` next parameterisations for ``context`` by active acquisition, best first.

    ``severe`` (n,) marks which of the model's training points were severe failures (None: no
    labels, so no candidate is avoided). ``batch`` (count > 1): ``believer``, the greedy batch of
    :func:`execplain.reasoning.acquire.select_batch`, or ``top``, the count best by the single-point criterion."""
    settings = settings or AcquisitionSettings()
    if batch not in BATCHES:
        raise InputError(f"batch must be one of {', '.join(BATCHES)}, got {batch!r}", field="batch")
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_SUGGESTIONS:
        raise InputError(f"count must be an integer in [1, {MAX_SUGGESTIONS}], got {count!r}", field="count")
    spec = model.spec
    sm = model.success_model
    if not isinstance(sm, SuccessModel):
        raise InputError(
            f"suggest needs the exact GP; this model's F is sparse ({sm.n_train} experiences): "
            "learn with a larger max_exact or from fewer experiences",
            field="model",
        )
    if severe is not None:
        severe = np.asarray(severe, dtype=float)
        if severe.shape != sm.y.shape:
            raise InputError(f"severe must give one label per training point ({sm.y.shape[0]}), got {severe.shape}", field="severe")
    ctx = parse_context(spec, context)
    low = np.asarray([q.low for q in spec.parameters])
    high = np.asarray([q.high for q in spec.parameters])
    rng = np.random.default_rng(check_seed(seed))
    n = max(4 * settings.candidates, count)
    if spec.mixed:  # the training points as parameters in this context, F's length scales per parameter (chain rule)
        P_train = invert_features(spec, ctx, sm.X, low, high)
        ls = np.median(parameter_length_scales(sm.length_scale, jacobian_at(spec, ctx, P_train)), axis=0)
        params = local_candidates(P_train, ls, low, high, list(range(len(low))), rng, n)
    else:
        params = local_candidates(sm.X, sm.length_scale, low, high, list(spec.parameter_dims), rng, n)
    Xc = features(spec, environment(spec, ctx, params))
    risk = condition(sm, sm.X, severe) if severe is not None and severe.any() else None
    episode = int(sm.X.shape[0])  # the next execution's index (``alternate`` takes turns by it)
    scores = score_candidates(AcquisitionModels(sm, risk), Xc, settings, episode)
    given: np.ndarray | None = None
    if count > 1 and batch == "believer":
        picked = select_batch(ranking_model(sm, Xc, settings), Xc, scores, settings, count, keys=params)
        best, given = picked.index, picked.std_given_earlier
    else:
        best = select(scores, count, settings.risk_kappa)
    g = model.ground(ctx, params[best])
    mode_name = spec.modes[g.mode]
    mp = model.preconditions.get(mode_name)
    verdict = model.checker().check(g.states, np.full(best.size, g.mode, dtype=spec.code_dtype)) if mp is not None and mp.learned else None
    out = []
    for j, i in enumerate(best.tolist()):
        text = why(scores, i, settings, episode)
        if given is not None and j > 0:
            text += f"; batch pick {j + 1} of {count}: F's std given the earlier picks {float(given[j]):.2f}"
        violated: tuple[str, ...] = ()
        accepted: bool | None = None
        if verdict is None:
            text += f"; R has not learned mode {mode_name} yet"
        else:
            v = verdict.verdict(j)
            accepted, violated = bool(v.accepted), tuple(v.reasons)
            text += "; R accepts" if accepted else f"; R rejects it ({', '.join(violated)}): executing it tests R"
        out.append(
            Suggestion(
                {q.name: float(x) for q, x in zip(spec.parameters, params[i])},
                mode_name,
                float(scores.f_mean[i]),
                float(scores.f_std[i]),
                float(scores.risk_mean[i]),
                float(scores.risk_std[i]),
                bool(scores.safe[i]),
                accepted,
                violated,
                text,
            )
        )
    n_severe = 0 if severe is None else int(severe.sum())
    return SuggestResult(out, n, int(scores.safe.sum()), n_severe, settings, batch)
