"""The paper's experiments end to end with the simulated teacher (Sec. IV, Tables I and II).

Algorithm 1 collects `n_train` experiences with the training sampler, learns M = (R, F), then
`n_eval` fresh randomised scenes are each executed four times: with the training sampler
(*before learning*), with Algorithm 2 without verification (*R- opt*), with it (*R+ opt*), and
with execplain's default ``guided`` sampler (verified, F >= tau at the sample, best of a group).
Episodes run in worker processes, one PyBullet DIRECT client each; every episode is seeded by
(seed, phase, index), so results do not depend on the number of workers.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from execplain.reasoning.model import ExecutionModel, learn_model
from execplain.rules.errors import InputError
from execplain.rules.spec import paper_action
from execplain.sim.active import learning_curve, run_active_training
from execplain.sim.curve_plot import plot_learning_curves
from execplain.sim.executors import Episode
from execplain.sim.plots import plot_success_map, plot_training
from execplain.sim.protocol import Trial, make_trial
from execplain.sim.scenarios import DEFAULT_WORLD
from execplain.sim.scenarios import scenario as get_scenario
from execplain.sim.settings import ALGORITHM2_F, ExperimentSettings
from execplain.sim.trials import count_outcomes, run_trials, sampled_trials, start_episode_runner

__all__ = [
    "ExperimentResult",
    "ExperimentSettings",
    "run_experiment",
    "write_outputs",
    "format_table",
    "METHODS",
    "MODEL_METHODS",
    "METHOD_TITLES",
    "ALGORITHM2_F",
]

METHODS: tuple[str, ...] = ("before", "r_minus", "r_plus", "guided")
MODEL_METHODS: tuple[str, ...] = ("r_minus", "r_plus", "guided")  # the sampling methods of reasoning.sample
METHOD_TITLES = {"before": "Before learning", "r_minus": "R- opt", "r_plus": "R+ opt", "guided": "guided"}


@dataclass
class ExperimentResult:
    """Counts per method, the learned model and every episode, as written to `results.json`."""

    scenario: str
    seed: int
    counts: dict[str, dict[str, int]]
    preconditions: dict[str, list[dict[str, Any]]]
    description: str
    seconds: float
    train: list[Episode] = field(default_factory=list)
    evaluation: dict[str, list[Episode]] = field(default_factory=dict)
    model_json: dict[str, Any] = field(default_factory=dict)
    fallbacks: dict[str, int] = field(default_factory=dict)
    workers: int = 1
    acquisition: str = "random"
    learning_curve: list[dict[str, int]] = field(default_factory=list)
    success_models: dict[str, str] = field(default_factory=dict)
    world: str = DEFAULT_WORLD

    def to_json(self) -> dict[str, Any]:
        episodes = len(self.train) + sum(len(v) for v in self.evaluation.values())
        doc: dict[str, Any] = {"scenario": self.scenario, "seed": self.seed}
        doc.update({m: self.counts[m] for m in METHODS})
        doc["train"] = self.counts["train"]
        doc["preconditions"] = self.preconditions
        doc["seconds"] = round(self.seconds, 3)
        doc["workers"] = self.workers
        doc["episodes"] = episodes
        doc["sampling_fallbacks"] = self.fallbacks
        doc["acquisition"] = self.acquisition
        doc["learning_curve"] = self.learning_curve
        doc["success_models"] = self.success_models  # which F each column sampled with: "paper" or "execplain"
        doc["world"] = self.world
        return doc


def run_experiment(
    scenario: str,
    settings: ExperimentSettings | None = None,
    *,
    out: str | Path | None = None,
    snapshots: bool = True,
    progress: bool = False,
    on_progress: Callable[[int, int], None] | None = None,
) -> ExperimentResult:
    """Algorithm 1 with the simulated teacher, then the evaluations, as ``settings`` say (default
    :class:`ExperimentSettings`); see the module doc.

    ``out``: the folder for :func:`write_outputs` (with a snapshot of each phase's first episode
    where ``snapshots``); ``progress`` draws a terminal bar; ``on_progress(done, total)`` is called
    after every episode (e.g. to update a job record). A scenario not in the registry is an
    InputError naming ``scenario``."""
    s = settings if settings is not None else ExperimentSettings()
    entry = get_scenario(scenario)
    n_train, n_eval, seed, tau, noise, world = s.n_train, s.n_eval, s.seed, s.tau, s.noise, s.world
    started = time.perf_counter()
    out_dir = Path(out) if out is not None else None
    snap_dir = out_dir / "snapshots" if (out_dir is not None and snapshots) else None
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)

    def snap(phase: str, i: int) -> Path | None:
        return snap_dir / f"{phase}-{i:03d}.png" if snap_dir is not None and i == 0 else None

    pool = start_episode_runner(s.executor, s.workers, s.address)
    bar = None
    if progress:
        from tqdm import tqdm  # imported here: only a terminal run draws a bar

        bar = tqdm(total=n_train + len(METHODS) * n_eval, desc=scenario, unit="episode", leave=False)
    total = n_train + len(METHODS) * n_eval
    done_count = 0

    def tick(n: int) -> None:
        nonlocal done_count
        done_count += n
        if bar is not None:
            bar.update(n)
        if on_progress is not None:
            on_progress(done_count, total)

    try:
        if s.acquisition == "random":
            train_trials = [make_trial(scenario, seed, "train", i, snapshot=snap("train", i), world=world) for i in range(n_train)]
            train = run_trials(train_trials, pool, tick)
        else:
            train = run_active_training(scenario, seed, n_train, pool, tick, snap, s.acquisition_settings, world=world)
        experiences = [e.experience for e in train]
        model = learn_model(entry.spec(), experiences, object_name=entry.object, noise=noise, metadata={"world": world})
        algorithm2 = model
        if s.algorithm2_f == "paper":
            try:  # the same R (learned from the same experiences), the authors' F
                algorithm2 = learn_model(paper_action(entry.action), experiences, object_name=entry.object, paper_gp=True)
            except InputError:  # their alpha cannot factor these experiences: the column says which F it used
                algorithm2 = model
        used = "paper" if algorithm2 is not model else "execplain"
        success_models = {"r_minus": used, "r_plus": used, "guided": "execplain"}
        planned: dict[str, list[Trial]] = {
            "before": [
                make_trial(scenario, seed, "before", i, scene_phase="eval", snapshot=snap("before", i), world=world) for i in range(n_eval)
            ]
        }
        fallbacks = {}
        for method in MODEL_METHODS:
            trials, missing = sampled_trials(
                model if method == "guided" else algorithm2,
                scenario,
                seed,
                n_eval,
                phase=method,
                scene_phase="eval",
                method=method,
                tau=tau,
                world=world,
            )
            fallbacks[method] = len(missing)
            if snap_dir is not None and trials:
                trials[0] = replace(trials[0], snapshot=str(snap(method, 0)))
            planned[method] = trials
        flat = [t for m in METHODS for t in planned[m]]
        done = run_trials(flat, pool, tick)
        curve = []
        if s.curve_block:
            curve = learning_curve(
                scenario,
                seed,
                experiences,
                s.curve_block,
                min(n_eval, s.curve_eval or n_eval),
                tau=tau,
                noise=noise,
                pool=pool,
                final=done[METHODS.index("guided") * n_eval : (METHODS.index("guided") + 1) * n_eval],
                world=world,
            )
    finally:
        if pool is not None:
            pool.shutdown()
        if bar is not None:
            bar.close()
    evaluation = {m: done[k * n_eval : (k + 1) * n_eval] for k, m in enumerate(METHODS)}
    counts = {"train": count_outcomes(train), **{m: count_outcomes(evaluation[m]) for m in METHODS}}
    preconditions = {
        mode: [{"relation": lit.relation, "value": lit.value} for lit in mp.preconditions] for mode, mp in model.preconditions.items()
    }
    result = ExperimentResult(
        scenario=scenario,
        seed=seed,
        counts=counts,
        preconditions=preconditions,
        description=model.describe(),
        seconds=time.perf_counter() - started,
        train=train,
        evaluation=evaluation,
        model_json=model.to_json(),
        fallbacks=fallbacks,
        workers=s.workers,
        acquisition=s.acquisition,
        learning_curve=curve,
        success_models=success_models,
        world=world,
    )
    if out_dir is not None:
        write_outputs(result, out_dir)
    return result


def write_outputs(result: ExperimentResult, out_dir: Path) -> None:
    """results.json, model.json, experiences.jsonl (training), evaluation.jsonl, episodes.jsonl
    (diagnostics), the training plot (Fig. 3 or Fig. 4) and the GP success map with R's region."""
    (out_dir / "results.json").write_text(json.dumps(result.to_json(), indent=2) + "\n")
    (out_dir / "model.json").write_text(json.dumps(result.model_json) + "\n")
    with open(out_dir / "experiences.jsonl", "w") as fh:
        for ep in result.train:
            fh.write(json.dumps(ep.experience) + "\n")
    with open(out_dir / "evaluation.jsonl", "w") as fh:
        for method in METHODS:
            for ep in result.evaluation[method]:
                fh.write(json.dumps(ep.experience) + "\n")
    with open(out_dir / "episodes.jsonl", "w") as fh:
        rows = [("train", ep) for ep in result.train] + [(m, ep) for m in METHODS for ep in result.evaluation[m]]
        for phase, ep in rows:
            fh.write(json.dumps({"phase": phase, "experience": ep.experience, "diagnostics": ep.diagnostics}) + "\n")
    training = [ep.experience for ep in result.train]
    plot_training(result.scenario, training, out_dir / get_scenario(result.scenario).plots.figure)
    plot_success_map(ExecutionModel.from_json(result.model_json), training, out_dir / "success_map.png", f"{result.scenario}: F and R")
    if result.learning_curve:
        plot_learning_curves(
            {result.scenario: {result.acquisition: [result.learning_curve]}},
            out_dir / "learning_curve.png",
            f"seed {result.seed}: guided successes after n training episodes",
        )


def format_table(result: ExperimentResult) -> str:
    """The paper's Table I / II layout: successes (and severe failures) out of n per method."""
    n = result.counts["before"]["trials"]
    what = get_scenario(result.scenario).plots.table
    cols = [METHOD_TITLES[m] for m in METHODS]
    width = max(len(c) for c in cols) + 2
    lines = [f"Successful {what} (out of {n}), seed {result.seed}", " " * 18 + "".join(c.rjust(width) for c in cols)]
    lines.append("successes".ljust(18) + "".join(str(result.counts[m]["successes"]).rjust(width) for m in METHODS))
    lines.append("severe failures".ljust(18) + "".join(str(result.counts[m]["severe"]).rjust(width) for m in METHODS))
    t = result.counts["train"]
    lines.append(
        f"training ({result.acquisition}): {t['successes']}/{t['trials']} successful, {t['severe']} severe; "
        f"whole experiment {result.seconds:.1f} s"
    )
    if result.learning_curve:
        lines.append(
            "learning curve (guided successes after n training episodes): "
            + ", ".join(f"{p['episodes']}: {p['successes']}/{p['trials']}" for p in result.learning_curve)
        )
    if any(result.fallbacks.values()):
        lines.append(
            "sampling fallbacks (no sample in that scene; the training sampler was used): "
            + ", ".join(f"{METHOD_TITLES[m]} {n}" for m, n in result.fallbacks.items() if n)
        )
    lines.append("")
    lines.append("Learned preconditions:")
    lines.append(result.description)
    return "\n".join(lines)
