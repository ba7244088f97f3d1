"""Collecting experiences at scale: ``execplain collect``.

A sampler turns (scenario, seed, episodes, model) into trials; SAMPLERS maps names to them so new
acquisition strategies plug in by name (``random``: the training sampler of Algorithm 1, the
same episodes as ``experiment``'s training phase for the same seed; ``model``: one ``guided``
sample of a learned model per scene). Sequential samplers choose each episode from the ones
before it (``active``: :mod:`execplain.sim.active`), so their episodes run one at a time. Trials run on any
sim.runners runner; episodes are seeded by (seed, phase, index), so the local pool and Ray give
the same experiences.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from execplain.reasoning.sample import check_seed
from execplain.rules.errors import InputError
from execplain.sim.active import run_active_training
from execplain.sim.protocol import Trial, make_trial
from execplain.sim.runners import check_executor
from execplain.sim.scenarios import DEFAULT_WORLD
from execplain.sim.scenarios import scenario as get_scenario
from execplain.sim.scenarios import world as get_world
from execplain.sim.trials import check_counts, run_trials, sampled_trials, start_episode_runner

__all__ = ["collect", "Collected", "SAMPLERS", "SEQUENTIAL_SAMPLERS", "SAMPLER_NAMES", "Sampler", "random_trials", "model_trials"]

# (scenario, seed, episodes, model) -> (trials, indices of the episodes that fell back to the training sampler)
Sampler = Callable[..., tuple[list[Trial], list[int]]]  # (scenario, seed, episodes, model, world=...)


@dataclass(frozen=True)
class Collected:
    """The collected experiences in episode order, and the episodes where the sampler had no
    parameters of its own (the model found no sample in that scene) and the training sampler's were used."""

    experiences: list[dict[str, Any]]
    fallbacks: list[int] = field(default_factory=list)


def random_trials(scenario: str, seed: int, episodes: int, model: Any = None, world: str = DEFAULT_WORLD) -> tuple[list[Trial], list[int]]:
    """Algorithm 1's training sampler on the training scenes (no model needed)."""
    return [make_trial(scenario, seed, "train", i, world=world) for i in range(episodes)], []


def model_trials(scenario: str, seed: int, episodes: int, model: Any = None, world: str = DEFAULT_WORLD) -> tuple[list[Trial], list[int]]:
    """One ``guided`` sample of ``model`` per training scene; the training sampler where it finds
    none (no success seen in the scene's mode, or no acceptable candidate). A model of another
    action than the scenario's is an InputError naming ``model``, not a silent fallback."""
    if model is None:
        raise InputError("the model sampler needs a model", field="model")
    action = get_scenario(scenario).action
    if model.spec.name != action:
        raise InputError(f"the model is of action {model.spec.name!r}; scenario {scenario!r} needs a model of {action!r}", field="model")
    return sampled_trials(model, scenario, seed, episodes, phase="train", sample_phase="guided", world=world)


SAMPLERS: dict[str, Sampler] = {"random": random_trials, "model": model_trials}


def _active(
    scenario: str, seed: int, episodes: int, runner: Any, progress: Callable[[int], None] | None, world: str = DEFAULT_WORLD
) -> list[Any]:
    return run_active_training(scenario, seed, episodes, runner, progress, world=world)


SEQUENTIAL_SAMPLERS: dict[str, Callable[..., list[Any]]] = {"active": _active}
SAMPLER_NAMES: tuple[str, ...] = tuple(sorted({*SAMPLERS, *SEQUENTIAL_SAMPLERS}))


def collect(
    scenario: str,
    episodes: int,
    *,
    sampler: str = "random",
    model: Any = None,
    seed: int = 0,
    executor: str = "local",
    workers: int = 1,
    address: str | None = None,
    progress: Callable[[int], None] | None = None,
    world: str = DEFAULT_WORLD,
) -> Collected:
    """``episodes`` experiences of ``scenario`` in simulation (in ``world``), in episode order, and the fallbacks."""
    get_scenario(scenario)
    get_world(world)
    if sampler not in SAMPLER_NAMES:
        raise InputError(f"sampler must be one of {', '.join(SAMPLER_NAMES)}, got {sampler!r}", field="sampler")
    check_counts(episodes=(episodes, 1))
    check_executor(executor, workers, address)
    check_seed(seed, optional=False, upper=2**32 - 1)
    runner = start_episode_runner(executor, workers, address)
    try:
        if sampler in SEQUENTIAL_SAMPLERS:
            return Collected([e.experience for e in SEQUENTIAL_SAMPLERS[sampler](scenario, seed, episodes, runner, progress, world=world)])
        trials, fallbacks = SAMPLERS[sampler](scenario, seed, episodes, model, world=world)
        return Collected([e.experience for e in run_trials(trials, runner, progress)], fallbacks)
    finally:
        if runner is not None:
            runner.shutdown()
