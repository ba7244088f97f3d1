"""Algorithm 1 with active acquisition of the teacher's episodes, and the learning curve.

``random`` (the paper's protocol) draws every training execution from the training sampler.
``active`` draws the first episodes so (the bootstrap), then, per episode, ``settings.candidates``
candidates from the same training sampler's distribution (vectorised) and executes the one that
:mod:`execplain.reasoning.acquire` ranks best among those its severity GP predicts safe. The scenes are
the training scenes of the random protocol (seeded by (seed, "train", i)); only the parameters
differ. The learning curve is the ``guided`` success on fixed evaluation scenes after each block
of training episodes.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from execplain.reasoning.acquire import (
    AcquisitionModels,
    AcquisitionSettings,
    default_settings,
    fit_acquisition_models,
    score_candidates,
    select,
)
from execplain.reasoning.model import learn_model
from execplain.reasoning.samplers import Guided
from execplain.rules.errors import ExecplainError
from execplain.rules.experiences import parse_context, parse_experiences
from execplain.rules.relations import environment, features
from execplain.sim.executors import Episode
from execplain.sim.protocol import PHASES, make_trial, prepare_scene
from execplain.sim.runners import Runner
from execplain.sim.scenarios import DEFAULT_WORLD
from execplain.sim.scenarios import scenario as get_scenario
from execplain.sim.trials import count_outcomes, run_trials, sampled_trials

ON_POLICY_SAMPLES = 64  # M's guided samples ranked per episode with settings.on_policy_from

__all__ = ["training_candidates", "experience_arrays", "ActiveSampler", "active_parameters", "run_active_training", "learning_curve"]


def training_candidates(
    scenario: str, context: Mapping[str, Any], rng: np.random.Generator, n: int, front_margin: float = 0.0, world: str = DEFAULT_WORLD
) -> np.ndarray:
    """n draws (n, p) of the scenario's training sampler's distribution in `world` for one context,
    at once; ``front_margin`` (m) widens a grasp's dx range towards the robot (0: the sampler's own support)."""
    return get_scenario(scenario).training_in(world).candidates(context, rng, n, front_margin)


def experience_arrays(spec: Any, experiences: Sequence[Mapping[str, Any]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Features X = g(E) (n, w), success (n,) and severe (n,) labels of validated experiences."""
    data = parse_experiences(spec, experiences)
    X = features(spec, environment(spec, data.context, data.parameters))
    severe = np.asarray([s == "severe" for s in data.severity], dtype=float)
    return X, data.success.astype(float), severe


def _candidate_features(spec: Any, context: Mapping[str, Any], params: np.ndarray) -> np.ndarray:
    return features(spec, environment(spec, parse_context(spec, context), params))


def sampler_frame(scenario: str, X: np.ndarray) -> np.ndarray:
    """Features X (n, w) in the training sampler's own frame, where its distribution is the same in
    every context (the registry's frame): a pull's duration as the offset from the nominal pull time
    max(0, rel_x) / speed (Algorithm 1 pulls "around the optimal pull time"); a grasp's offsets are
    already relative to the handle box, so they stay."""
    return get_scenario(scenario).frame(X)


class ActiveSampler:
    """The ``active`` training sampler with its GPs kept between calls (hyperparameters are
    re-optimised every ``settings.refit_every`` episodes, otherwise reused). Default settings:
    :func:`execplain.reasoning.acquire.default_settings` of the action's kind (straddle after 5 random
    episodes for the handle grasps; for pulling ucb after 2, ranked in :func:`sampler_frame`,
    ``settings.frame`` ``sampler``)."""

    def __init__(self, scenario: str, settings: AcquisitionSettings | None = None, world: str = DEFAULT_WORLD) -> None:
        self.scenario = scenario
        self.entry = get_scenario(scenario)
        self.training = self.entry.training_in(world)
        self.spec = self.entry.spec()
        self.settings = settings or default_settings(self.spec.kind)
        self._models: AcquisitionModels | None = None
        self._fitted_at = 0

    def _frame(self, X: np.ndarray) -> np.ndarray:
        return self.entry.frame(X) if self.settings.frame == "sampler" else X

    def models(self, experiences: Sequence[Mapping[str, Any]]) -> AcquisitionModels:
        """F and the severity GP on the experiences so far (in the acquisition's frame)."""
        X, y, severe = experience_arrays(self.spec, experiences)
        X = self._frame(X)
        n = X.shape[0]
        refit = self._models is None or n - self._fitted_at >= self.settings.refit_every
        self._models = fit_acquisition_models(X, y, severe, previous=self._models, refit=refit, restarts=self.settings.fit_restarts)
        if refit:
            self._fitted_at = n
        return self._models

    def on_policy_candidates(
        self, experiences: Sequence[Mapping[str, Any]], context: Mapping[str, Any], rng: np.random.Generator
    ) -> np.ndarray | None:
        """From episode ``settings.on_policy_from`` on, ON_POLICY_SAMPLES of the current model M's own
        ``guided`` samples for ``context`` (p columns): what the learned sampler would execute;
        None before, or where M cannot be learned or sampled yet."""
        start = self.settings.on_policy_from
        if not 0 < start <= len(experiences):
            return None
        try:
            model = learn_model(self.spec, experiences, object_name=self.entry.object)
            samples = model.sample(dict(context), Guided(), count=ON_POLICY_SAMPLES, seed=int(rng.integers(2**31)))
        except ExecplainError:
            return None
        return np.asarray([[s.parameters[q.name] for q in self.spec.parameters] for s in samples], dtype=float)

    def __call__(self, experiences: Sequence[Mapping[str, Any]], context: Mapping[str, Any], rng: np.random.Generator) -> dict[str, float]:
        """The next execution's parameters for ``context`` given the experiences so far."""
        if len(experiences) < self.settings.bootstrap:
            return self.training.parameters(context, rng)
        models = self.models(experiences)
        params = self.training.candidates(context, rng, self.settings.candidates, self.settings.front_margin)
        policy = self.on_policy_candidates(experiences, context, rng)
        drawn = params.shape[0]
        if policy is not None:  # ranked beside the sampler's draws (their range sets the length-scale cap), chosen among M's
            params = np.concatenate([params, policy])
        scores = score_candidates(models, self._frame(_candidate_features(self.spec, context, params)), self.settings, len(experiences))
        if policy is not None:
            scores, params = scores.take(np.arange(drawn, params.shape[0])), params[drawn:]
        best = int(select(scores, 1, self.settings.risk_kappa)[0])
        return {q.name: round(float(v), 5) for q, v in zip(self.spec.parameters, params[best])}


def active_parameters(
    experiences: Sequence[Mapping[str, Any]],
    scenario: str,
    context: Mapping[str, Any],
    rng: np.random.Generator,
    settings: AcquisitionSettings | None = None,
    world: str = DEFAULT_WORLD,
) -> dict[str, float]:
    """The ``active`` choice for one episode from scratch (the sampler signature of ``collect``)."""
    return ActiveSampler(scenario, settings, world)(experiences, context, rng)


def run_active_training(
    scenario: str,
    seed: int,
    n_train: int,
    pool: Runner | None = None,
    tick: Callable[[int], None] | None = None,
    snapshot: Callable[[str, int], Path | None] | None = None,
    settings: AcquisitionSettings | None = None,
    world: str = DEFAULT_WORLD,
) -> list[Episode]:
    """Algorithm 1's training loop with ``active`` acquisition: one episode at a time, each chosen
    from the experiences before it, on the random protocol's training scenes."""
    sampler = ActiveSampler(scenario, settings, world)
    episodes: list[Episode] = []
    for i in range(n_train):
        _, context = prepare_scene(scenario, seed, "train", i, world)
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), PHASES["train"], int(i), 1]))
        params = sampler([e.experience for e in episodes], context, rng)
        trial = make_trial(scenario, seed, "train", i, parameters=params, snapshot=snapshot("train", i) if snapshot else None, world=world)
        episodes += run_trials([trial], pool, tick)
    return episodes


def learning_curve(
    scenario: str,
    seed: int,
    experiences: Sequence[Mapping[str, Any]],
    block: int,
    n_eval: int,
    *,
    tau: float = 0.5,
    noise: float | None = None,
    pool: Runner | None = None,
    final: Sequence[Episode] | None = None,
    world: str = DEFAULT_WORLD,
) -> list[dict[str, int]]:
    """``guided`` on the first ``n_eval`` evaluation scenes after every ``block`` training episodes.

    A point whose model cannot be learned (no success yet) or sampled counts the training
    sampler's episodes instead (``fallbacks``). ``final``: the main evaluation's guided episodes,
    reused for the last point (the same scenes and seeds)."""
    entry = get_scenario(scenario)
    spec = entry.spec()
    n = len(experiences)
    sizes = list(range(block, n, block)) + [n]
    curve = []
    for k in sizes:
        if k == n and final is not None:
            episodes, fallbacks = list(final)[:n_eval], None
        else:
            try:
                model = learn_model(spec, experiences[:k], object_name=entry.object, noise=noise)
                trials, missing = sampled_trials(model, scenario, seed, n_eval, phase="guided", scene_phase="eval", tau=tau, world=world)
                fallbacks = len(missing)
            except ExecplainError:  # no model yet (e.g. no success among the first k)
                trials = [make_trial(scenario, seed, "guided", i, scene_phase="eval", world=world) for i in range(n_eval)]
                fallbacks = n_eval
            episodes = run_trials(trials, pool)
        point = {"episodes": k, **count_outcomes(episodes)}
        if fallbacks is not None:
            point["fallbacks"] = fallbacks
        curve.append(point)
    return curve
