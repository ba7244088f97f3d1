"""Running trials: in order on any runner, their outcome counts, and trials whose parameters a
learned model samples (one sample per scene, else the training sampler)."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from execplain.reasoning.samplers import sampler_for
from execplain.rules.errors import InputError, ModeNotLearnedError, SamplingError
from execplain.sim.executors import Episode
from execplain.sim.protocol import Trial, episode_seed, make_trial, run_trial
from execplain.sim.runners import Runner, start_runner
from execplain.sim.scenarios import DEFAULT_WORLD
from execplain.sim.world import process_client

__all__ = ["NO_SAMPLE", "start_episode_runner", "run_trials", "count_outcomes", "sampled_trials", "check_counts"]

# A model has no sample for a scene: the mode was never seen succeeding, or no candidate passed.
NO_SAMPLE = (ModeNotLearnedError, SamplingError)


def start_episode_runner(executor: str = "local", workers: int = 1, address: str | None = None) -> Runner | None:
    """A sim.runners runner whose worker processes open their PyBullet client at start."""
    return start_runner(executor, workers, address, initializer=process_client)


def run_trials(trials: Sequence[Trial], runner: Runner | None = None, progress: Callable[[int], None] | None = None) -> list[Episode]:
    """Execute trials in order (in ``runner`` if given: a process pool or a Ray runner); ``progress(1)`` after each."""
    results: list[Episode] = []
    iterator: Iterable[Episode] = runner.map(run_trial, trials, chunksize=2) if runner is not None else map(run_trial, trials)
    for episode in iterator:
        results.append(episode)
        if progress is not None:
            progress(1)
    return results


def count_outcomes(episodes: Sequence[Episode]) -> dict[str, int]:
    """Trials, successes and severe failures of some episodes."""
    return {
        "trials": len(episodes),
        "successes": sum(e.success for e in episodes),
        "severe": sum(e.severity == "severe" for e in episodes),
    }


def sampled_trials(
    model: Any,
    scenario: str,
    seed: int,
    n: int,
    *,
    phase: str,
    scene_phase: str | None = None,
    method: str = "guided",
    tau: float = 0.5,
    sample_phase: str = "sample",
    options: Mapping[str, Any] | None = None,
    world: str = DEFAULT_WORLD,
) -> tuple[list[Trial], list[int]]:
    """One ``method`` sample of ``model`` per scene (of ``scene_phase`` or ``phase``, index i),
    seeded by (seed, ``sample_phase``, i); where the model has none (NO_SAMPLE), the training
    sampler's parameters of the ``phase`` stream. Returns the trials and the fallback indices.
    ``options``: further keywords of the sampler (e.g. guided's ``robust_step``)."""
    sampler = sampler_for(method, tau=tau, **(options or {}))  # the edges' spellings, as the CLI and REST map them
    trials, fallbacks = [], []
    for i in range(n):
        base = make_trial(scenario, seed, phase, i, scene_phase=scene_phase, parameters={}, world=world)
        params: dict[str, float] | None
        try:
            sample = model.sample(base.context, sampler, count=1, seed=episode_seed(seed, sample_phase, i))[0]
            params = {k: round(float(v), 6) for k, v in sample.parameters.items()}
        except NO_SAMPLE:
            params = None
            fallbacks.append(i)
        trials.append(make_trial(scenario, seed, phase, i, scene_phase=scene_phase, parameters=params, world=world))
    return trials, fallbacks


def check_counts(**counts: tuple[int | None, int]) -> None:
    """InputError naming the argument unless every count is an integer >= its lower bound (None: not given)."""
    for name, (value, low) in counts.items():
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise InputError(f"{name} must be an integer of at least {low}, got {value!r}", field=name)
