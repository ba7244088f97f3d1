"""Transfer to an object never seen, in simulation (the authors' IROS 2021 follow-up).

``run_transfer_experiment(scenario)`` runs the scenario's own experiment (Algorithm 1 on the
object, then before / R- / R+ / guided on the evaluation scenes), learns the source models from
the scenario's transfer sources (sim.scenarios: the drawer and fridge handles for a new handle,
the cup for new tableware, and each other for the paper's own) in the same run with the same
seed, and executes ``n_eval`` episodes on the same evaluation scenes with the transferred model:
before each one the candidates are scored (reasoning.transfer), the best one samples (guided),
and the outcome updates that candidate's Beta counts. Grasp models are learned in
``grasp_handle_relative`` units (offsets along and across the bar in half extents of the box).
"""

from __future__ import annotations

import json
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from execplain.reasoning.model import learn_model
from execplain.reasoning.samplers import Guided
from execplain.reasoning.transfer import transfer_model
from execplain.rules.errors import InputError
from execplain.rules.ontology import load_ontology
from execplain.rules.relative import relative_experiences, to_metric
from execplain.rules.spec import load_action
from execplain.sim.executors import Episode
from execplain.sim.experiment import ExperimentResult, run_experiment, write_outputs
from execplain.sim.protocol import episode_seed, make_trial, run_trial
from execplain.sim.scenarios import Scenario
from execplain.sim.scenarios import scenario as get_scenario
from execplain.sim.settings import ExperimentSettings
from execplain.sim.trials import NO_SAMPLE, count_outcomes, run_trials

__all__ = [
    "TransferResult",
    "TRANSFER_ACTIONS",
    "learn_sources",
    "run_transfer_trials",
    "run_transfer_experiment",
    "format_transfer",
    "check_transfer",
]

# The action spec a transfer learns in, per action.
TRANSFER_ACTIONS: dict[str, str] = {"grasp_handle": "grasp_handle_relative", "pull": "pull"}


@dataclass
class TransferResult:
    """The transfer episodes, the source chosen for each, and the final candidate scores."""

    scenario: str
    seed: int
    episodes: list[Episode]
    chosen: list[str]
    candidates: list[dict[str, Any]]
    fallbacks: int
    source_training: dict[str, dict[str, int]] = field(default_factory=dict)
    transfer_json: dict[str, Any] = field(default_factory=dict)

    @property
    def counts(self) -> dict[str, Any]:
        source = Counter(self.chosen).most_common(1)[0][0] if self.chosen else None
        return {
            "trials": len(self.episodes),
            "successes": sum(e.success for e in self.episodes),
            "severe": sum(e.severity == "severe" for e in self.episodes),
            "source": source,
        }

    def settled_after(self, source: str) -> int | None:
        """Executions after which every later choice was ``source`` (0: chosen from the start)."""
        for i in range(len(self.chosen) + 1):
            if all(c == source for c in self.chosen[i:]):
                return i if i < len(self.chosen) else None
        return None

    def to_json(self) -> dict[str, Any]:
        return {
            **self.counts,
            "choices": dict(Counter(self.chosen)),
            "chosen": self.chosen,
            "candidates": self.candidates,
            "sampling_fallbacks": self.fallbacks,
            "source_training": self.source_training,
        }


def learn_sources(
    scenario: str, settings: ExperimentSettings | None = None, pool: Any = None
) -> tuple[dict[str, Any], dict[str, dict[str, int]]]:
    """The source models of ``scenario`` learned from the paper's scenarios (same seed), in the
    transfer's units (``settings``' counts, seed, noise and world); returns {object: model} and the
    training counts per source scenario."""
    s = settings if settings is not None else ExperimentSettings()
    seed, world = s.seed, s.world
    entry = check_transfer(scenario)
    spec = load_action(TRANSFER_ACTIONS[entry.action])
    models, training = {}, {}
    for source in entry.sources:
        episodes = run_trials([make_trial(source, seed, "train", i, world=world) for i in range(s.n_train)], pool)
        experiences = relative_experiences(spec, [e.experience for e in episodes])
        obj = get_scenario(source).object
        models[obj] = learn_model(spec, experiences, object_name=obj, noise=s.noise, metadata={"scenario": source, "seed": seed})
        training[source] = count_outcomes(episodes)
    return models, training


def run_transfer_trials(
    scenario: str,
    models: dict[str, Any],
    settings: ExperimentSettings | None = None,
    *,
    force: str | None = None,
    ontology: Any = None,
) -> TransferResult:
    """``n_eval`` episodes on the evaluation scenes, each with the currently best-scoring source
    (or always ``force``), updating that source's Beta counts with the outcome. Sequential: each
    choice depends on the outcomes before it. ``settings``: n_eval, seed, tau and world."""
    s = settings if settings is not None else ExperimentSettings()
    seed, n_eval, tau, world = s.seed, s.n_eval, s.tau, s.world
    entry = get_scenario(scenario)
    onto = ontology or load_ontology()
    target = entry.object
    outcomes: dict[str, list[int]] = {o: [0, 0] for o in models}
    episodes, chosen, fallbacks = [], [], 0
    action = TRANSFER_ACTIONS[entry.action]
    for i in range(n_eval):
        if force is None:
            transferred = transfer_model(action, target, models, ontology=onto, outcomes={o: tuple(c) for o, c in outcomes.items()})
            source = transferred.metadata["transfer"]["source"]["object"]
        else:
            source = force
        model = models[source]
        base = make_trial(scenario, seed, "transfer", i, scene_phase="eval", parameters={}, world=world)
        try:
            sample = model.sample(base.context, Guided(tau=tau), count=1, seed=episode_seed(seed, "sample", i))[0]
            params = {k: round(v, 6) for k, v in to_metric(model.spec, base.context, sample.parameters).items()}
        except NO_SAMPLE:
            fallbacks += 1
            params = make_trial(scenario, seed, "before", i, scene_phase="eval", world=world).parameters
        episode = run_trial(make_trial(scenario, seed, "transfer", i, scene_phase="eval", parameters=params, world=world))
        episodes.append(episode)
        chosen.append(source)
        outcomes[source][0 if episode.success else 1] += 1
    final = transfer_model(action, target, models, ontology=onto, outcomes={o: tuple(c) for o, c in outcomes.items()})
    section = final.metadata["transfer"]
    return TransferResult(scenario, seed, episodes, chosen, section["candidates"], fallbacks, transfer_json=final.to_json())


def run_transfer_experiment(
    scenario: str,
    settings: ExperimentSettings | None = None,
    *,
    out: str | Path | None = None,
    snapshots: bool = True,
    progress: bool = False,
) -> tuple[ExperimentResult, TransferResult]:
    """The scenario's experiment plus the transfer evaluation, as ``settings`` say; ``results.json`` gains ``"transfer"``."""
    check_transfer(scenario)
    started = time.perf_counter()
    result = run_experiment(scenario, settings, snapshots=snapshots, progress=progress)
    models, training = learn_sources(scenario, settings)
    transfer = run_transfer_trials(scenario, models, settings)
    transfer.source_training = training
    result.seconds = time.perf_counter() - started
    if out is not None:
        out_dir = Path(out)
        out_dir.mkdir(parents=True, exist_ok=True)
        write_outputs(result, out_dir)
        doc = json.loads((out_dir / "results.json").read_text())
        doc["transfer"] = transfer.to_json()
        (out_dir / "results.json").write_text(json.dumps(doc, indent=2) + "\n")
        (out_dir / "transfer_model.json").write_text(json.dumps(transfer.transfer_json) + "\n")
        with open(out_dir / "transfer.jsonl", "w") as fh:
            for source, ep in zip(transfer.chosen, transfer.episodes):
                fh.write(json.dumps({"source": source, "experience": ep.experience, "diagnostics": ep.diagnostics}) + "\n")
    return result, transfer


def format_transfer(result: ExperimentResult, transfer: TransferResult) -> str:
    """Before learning / own model (guided) / transferred model, and how the source was chosen."""
    c = transfer.counts
    own, before = result.counts["guided"], result.counts["before"]
    lines = [
        f"Transfer to {scenario_object(result.scenario)} (out of {c['trials']}), seed {result.seed}",
        f"{'':18}{'Before learning':>17}{'own model (guided)':>20}{'transferred':>13}",
        f"{'successes':18}{before['successes']:>17}{own['successes']:>20}{c['successes']:>13}",
        f"{'severe failures':18}{before['severe']:>17}{own['severe']:>20}{c['severe']:>13}",
        f"source: {c['source']}; choices per source: {dict(Counter(transfer.chosen))}"
        + (f"; sampling fallbacks {transfer.fallbacks}" if transfer.fallbacks else ""),
        "final candidate scores: "
        + ", ".join(f"{d['object']} {d['score']:.3f} (Beta mean {d['beta']['mean']:.2f})" for d in transfer.candidates),
    ]
    return "\n".join(lines)


def scenario_object(scenario: str) -> str:
    return get_scenario(scenario).object


def check_transfer(scenario: str) -> Scenario:
    """The registry entry of ``scenario``; an InputError naming ``scenario`` where it lists no transfer sources."""
    entry = get_scenario(scenario)
    if not entry.sources:
        raise InputError(f"scenario {scenario!r} names no transfer sources in sim.scenarios", field="scenario")
    return entry
