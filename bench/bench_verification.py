"""Why R- equals R+ here: how many of R-'s samples violate R, and what a shifted scene does.

    python bench/bench_verification.py [--worlds panda floating] [--seeds 0-4] [--results FILE]

Per world, paper scenario and seed: the 50 training episodes, the model Algorithm 2 samples with
(the paper's F and features, R from the same experiences), then R-'s sample on each of the 50
evaluation scenes, checked against R by clingo: how many violate R, and the sample's distance to
the nearest successful training point. Then the same for *shifted* pull scenes (the object
anywhere from 0 to 30 cm behind the goal, not only at the marked spots of training): R- and R+ executed on the same 50 scenes, so whether verification's rejections matter
is measured, not assumed. Nothing of the world is changed for it.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.common import write_results
from execplain.reasoning.model import learn_model
from execplain.reasoning.samplers import sampler_for
from execplain.rules.spec import paper_action
from execplain.sim.protocol import episode_rng, episode_seed, make_trial, run_trial
from execplain.sim.scenarios import PAPER_SCENARIOS
from execplain.sim.scenarios import scenario as get_scenario
from execplain.sim.scenarios import world as get_world
from execplain.sim.scenes import PullScene
from execplain.sim.trials import NO_SAMPLE


def seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


@dataclass(frozen=True)
class ShiftedPullLayout:
    """The pull's layout with the object anywhere 0-30 cm behind the goal (uniform), not only at
    the marked spots the training scenes use: evaluation scenes the training never saw."""

    def sample(self, scene: PullScene, rng: np.random.Generator) -> PullScene:
        return replace(scene, distance=round(float(rng.uniform(0.0, 0.30)), 4))


def r_minus_report(model: Any, contexts: list[dict[str, Any]], successes: np.ndarray, seed: int) -> dict[str, Any]:
    """R-'s sample per context: violations of R, F's std there, distance to the nearest training success."""
    sampler = sampler_for("r_minus")
    names = [q.name for q in model.spec.parameters]
    violating, gaps, relations = 0, [], {}
    samples: list[dict[str, float] | None] = []
    for i, context in enumerate(contexts):
        try:
            s = model.sample(context, sampler, count=1, seed=episode_seed(seed, "sample", i))[0]
        except NO_SAMPLE:
            samples.append(None)
            continue
        samples.append(s.parameters)
        check = model.check(context, s.parameters)
        if not check.accepted:
            violating += 1
            for v in check.verdict.violated:
                key = str(v.to_json().get("relation", v))
                relations[key] = relations.get(key, 0) + 1
        if len(successes):
            x = np.asarray([s.parameters[n] for n in names])
            gaps.append(float(np.min(np.linalg.norm(successes - x, axis=1))))
    return {
        "samples": sum(p is not None for p in samples),
        "violate_R": violating,
        "violated_relations": relations,
        "gap_to_nearest_success_median": round(statistics.median(gaps), 6) if gaps else None,
        "_samples": samples,
    }


def page_table(runs: list[dict[str, Any]]) -> str:
    """docs/panda_world.md's table: per world and paper scenario, R-'s samples that violate R on the
    protocol's evaluation scenes per seed, how far they lie from a training success, and for pulls
    on shifted scenes the violations and R-'s and R+'s executed successes per seed."""
    groups: dict[tuple[str, str], dict[str, list[dict[str, Any]]]] = {}
    for r in runs:
        if "error" in r:
            continue
        groups.setdefault((r["world"], r["scenario"]), {}).setdefault(r["kind"], []).append(r)
    lines = [
        "| world | scenario | R- samples violating R, per seed (of 50) | to the nearest training success, median |"
        " shifted scenes: violating / R- / R+ successes, per seed |",
        "|---|---|---|---:|---|",
    ]
    for (world, name), kinds in groups.items():
        protocol = kinds.get("protocol", [])
        gap = statistics.median(r["gap_to_nearest_success_median"] for r in protocol)
        shifted = kinds.get("shifted scenes", [])
        shifted_text = (
            ", ".join(
                f"{r['violate_R']} / {r['executed']['r_minus']['successes']} / {r['executed']['r_plus']['successes']}" for r in shifted
            )
            if shifted
            else "-"
        )
        lines.append(f"| {world} | {name} | {' '.join(str(r['violate_R']) for r in protocol)} | {gap:.1e} | {shifted_text} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", nargs="+", default=["panda", "floating"])
    parser.add_argument("--seeds", default="0-4")
    parser.add_argument("--scenarios", nargs="+", default=list(PAPER_SCENARIOS))
    parser.add_argument("--results", default=None)
    args = parser.parse_args()
    started = time.perf_counter()
    rows = []
    for world in args.worlds:
        for name in args.scenarios:
            entry = get_scenario(name)
            for seed in seeds(args.seeds):
                train = [run_trial(make_trial(name, seed, "train", i, world=world)) for i in range(50)]
                experiences = [e.experience for e in train]
                try:
                    model = learn_model(paper_action(entry.action), experiences, object_name=entry.object, paper_gp=True)
                except Exception as err:  # no success to learn from: recorded, not measured
                    rows.append({"world": world, "scenario": name, "seed": seed, "error": str(err)[:120]})
                    print(json.dumps(rows[-1]), "load", load(), flush=True)
                    continue
                names = [q.name for q in model.spec.parameters]
                successes = np.asarray([[e["parameters"][n] for n in names] for e in experiences if e["success"]], dtype=float)
                contexts = [make_trial(name, seed, "r_minus", i, scene_phase="eval", parameters={}, world=world).context for i in range(50)]
                row = {
                    "world": world,
                    "scenario": name,
                    "seed": seed,
                    "kind": "protocol",
                    **r_minus_report(model, contexts, successes, seed),
                }
                row.pop("_samples")
                rows.append(row)
                print(json.dumps(row), "load", load(), flush=True)
                if entry.action != "pull":
                    continue
                # shifted evaluation scenes: execute R- and R+ on each
                w = get_world(world)
                shifted, contexts = [], []
                for i in range(50):
                    rng = episode_rng(seed, "eval", i)
                    scene = ShiftedPullLayout().sample(entry.sample_scene(rng), rng)
                    trial_scene, context = w.prepare_scene(entry.action, scene, rng)
                    shifted.append(trial_scene)
                    contexts.append(context)
                report = r_minus_report(model, contexts, successes, seed)
                counts = {}
                for method in ("r_minus", "r_plus"):
                    ok = severe = 0
                    for i, (trial_scene, context) in enumerate(zip(shifted, contexts)):
                        try:
                            params = model.sample(context, sampler_for(method), count=1, seed=episode_seed(seed, "sample", i))[0].parameters
                        except NO_SAMPLE:
                            continue
                        ep = w.execute_trial(entry.action, trial_scene, context, params, episode_seed(seed, "eval", i))
                        ok += bool(ep.experience["success"])
                        severe += ep.experience["severity"] == "severe"
                    counts[method] = {"successes": ok, "severe": severe}
                report.pop("_samples")
                row = {"world": world, "scenario": name, "seed": seed, "kind": "shifted scenes", **report, "executed": counts}
                rows.append(row)
                print(json.dumps(row), "load", load(), flush=True)
    wall = round(time.perf_counter() - started, 1)
    print(page_table(rows))
    print(f"{wall} s wall, load {load()}")
    if args.results:
        write_results(args.results, "verification", rows, worlds=args.worlds, seeds=args.seeds, scenarios=args.scenarios, wall_s=wall)


if __name__ == "__main__":
    main()
