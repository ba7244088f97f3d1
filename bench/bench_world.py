"""The panda world's own figures: what the teacher's episodes look like before any learning.

    python bench/bench_world.py [--seeds 0-4] [--grasp-seeds 0-9] [--results docs/results/panda_world.json]

- **pulls**: per object, the training episodes of every seed; how many left the table, and how many
  of those had been put 2 cm or more inside the edge by the pull itself (measured where the pull
  ended, and by the pull's own travel, duration x PULL_SPEED): the world's release must leave none.
- **teacher**: per grasp scenario, the training episodes' successes and severe failures per seed
  (the fridge must find >= 5 of 50 at every seed; the drawer >= 3 severe at the median).
- **before learning**: the training sampler on the evaluation scenes, every scenario, per seed
  (at most 25 of 50 everywhere).
- **mug vs bowl**: the same training scenes and parameters for both objects; how many outcomes
  differ (target >= 5 of 50), and how far apart the two end.

One process (the figures do not depend on the worker count); the load average is printed with
every row.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.common import spread, write_results
from execplain.sim.executors import PULL_SPEED
from execplain.sim.protocol import make_trial, run_trial
from execplain.sim.scenarios import SCENARIO_NAMES, SCENARIOS

LEFT = "the object left the table"
PULLS = ("pull_cup", "pull_mug", "pull_bowl")
GRASPS = tuple(n for n in SCENARIO_NAMES if SCENARIOS[n].action == "grasp_handle")


def seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def outcome(episode: Any) -> str:
    e = episode.experience
    return "success" if e["success"] else str(e["severity"])


def episodes(scenario: str, seed: int, phase: str, n: int) -> list[tuple[Any, Any]]:
    """(trial, episode) of `phase` (training scenes, or the evaluation scenes for "before")."""
    scene_phase = "eval" if phase == "before" else None
    out = []
    for i in range(n):
        trial = make_trial(scenario, seed, phase, i, scene_phase=scene_phase, world="panda")
        out.append((trial, run_trial(trial)))
    return out


def counts(eps: Sequence[tuple[Any, Any]]) -> dict[str, int]:
    got = [outcome(ep) for _, ep in eps]
    return {"episodes": len(got), "successes": got.count("success"), "severe": got.count("severe")}


def pull_report(name: str, runs: dict[int, list[tuple[Any, Any]]]) -> dict[str, Any]:
    left, inside_after_pull, inside_by_travel = 0, 0, 0
    release = []
    for eps in runs.values():
        for trial, ep in eps:
            d = ep.diagnostics
            scene = trial.scene.scene.scene
            release.append(sum(v * v for v in d["release_displacement_m"]) ** 0.5)
            if d["reason"] != LEFT:
                continue
            left += 1
            inside_after_pull += d["object_after_pull"][0] - scene.edge_x >= 0.02
            travel = PULL_SPEED * ep.experience["parameters"]["duration"]
            inside_by_travel += scene.object_position[0] - travel - scene.edge_x >= 0.02
    n = sum(len(v) for v in runs.values())
    return {
        "scenario": name,
        "episodes": n,
        "left_the_table": left,
        "left_although_the_pull_ended_2cm_inside": inside_after_pull,
        "left_although_the_pulls_travel_ended_2cm_inside": inside_by_travel,
        "release_displacement_m_median": round(statistics.median(release), 5),
        "release_displacement_m_max": round(max(release), 5),
    }


def compare(a: Sequence[tuple[Any, Any]], b: Sequence[tuple[Any, Any]]) -> dict[str, Any]:
    differ, gaps = 0, []
    for (ta, ea), (tb, eb) in zip(a, b):
        assert ta.parameters == tb.parameters, "the same parameters on the same scenes"
        differ += outcome(ea) != outcome(eb)
        gaps.append(abs(ea.diagnostics["object_final"][0] - eb.diagnostics["object_final"][0]))
    return {"episodes": len(a), "outcomes_differ": differ, "final_x_gap_mm_median": round(1000 * statistics.median(gaps), 2)}


def _section(runs: list[dict[str, Any]], name: str) -> list[dict[str, Any]]:
    return [r for r in runs if r["section"] == name]


def page_tables(runs: list[dict[str, Any]]) -> str:
    """docs/panda_world.md's tables: the teacher's episodes and before learning per scenario; the
    pulls that left the table per object; mug against bowl per seed."""
    teacher: dict[str, list[dict[str, Any]]] = {}
    for r in _section(runs, "teacher"):
        teacher.setdefault(r["scenario"], []).append(r)
    before: dict[str, list[dict[str, Any]]] = {}
    for r in _section(runs, "before_learning"):
        before.setdefault(r["scenario"], []).append(r)
    lines = [
        "| scenario | training successes per seed | training severe per seed | before learning | severe before learning |",
        "|---|---|---|---:|---:|",
    ]
    for name in before:
        t, b = teacher.get(name, []), before[name]
        seeds_text = f"{t[0]['seed']}-{t[-1]['seed']}" if t else "-"
        lines.append(
            f"| {name} | {' '.join(str(r['successes']) for r in t)} (seeds {seeds_text}) | {' '.join(str(r['severe']) for r in t)} |"
            f" {spread([r['successes'] for r in b])} | {spread([r['severe'] for r in b])} |"
        )
    pulls = [
        "| object | pull episodes | left the table | of them put 2 cm or more inside the edge by the pull | by the pull's travel | "
        "displacement after the pull, median (mm) |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in _section(runs, "pulls"):
        pulls.append(
            f"| {r['scenario']} | {r['episodes']} | {r['left_the_table']} | {r['left_although_the_pull_ended_2cm_inside']} |"
            f" {r['left_although_the_pulls_travel_ended_2cm_inside']} |"
            f" {1000 * r['release_displacement_m_median']:.2f} |"
        )
    pairs = ["| seed | outcomes that differ, mug vs bowl (of 50) | final x apart, median (mm) |", "|---:|---:|---:|"]
    for r in _section(runs, "mug_vs_bowl"):
        pairs.append(f"| {r['seed']} | {r['outcomes_differ']} | {r['final_x_gap_mm_median']:.2f} |")
    return "\n\n".join("\n".join(t) for t in (lines, pulls, pairs))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-4", help="seeds of the pulls, before learning and mug vs bowl")
    parser.add_argument("--grasp-seeds", default="0-9", help="seeds of the drawer's and the fridge's training episodes")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--results", default=None, help="write the figures to this JSON file (docs/results/panda_world.json)")
    args = parser.parse_args()
    started, cpu = time.perf_counter(), time.process_time()
    n = args.episodes
    runs: list[dict[str, Any]] = []

    def add(row: dict[str, Any]) -> None:
        runs.append(row)
        print(json.dumps(row), "load", load(), flush=True)

    train = {name: {s: episodes(name, s, "train", n) for s in seeds(args.seeds)} for name in PULLS}
    for name, by_seed in train.items():
        add({"section": "pulls", **pull_report(name, by_seed)})
    for s in seeds(args.seeds):
        add({"section": "mug_vs_bowl", "seed": s, **compare(train["pull_mug"][s], train["pull_bowl"][s])})
    for name in GRASPS:
        for s in seeds(args.grasp_seeds if name in ("drawer_handle", "fridge_handle") else args.seeds):
            add({"section": "teacher", "scenario": name, "seed": s, **counts(episodes(name, s, "train", n))})
    for name in PULLS:
        for s, eps in train[name].items():
            add({"section": "teacher", "scenario": name, "seed": s, **counts(eps)})
    for name in SCENARIO_NAMES:
        for s in seeds(args.seeds):
            add({"section": "before_learning", "scenario": name, "seed": s, **counts(episodes(name, s, "before", n))})
    wall, cpu_s = round(time.perf_counter() - started, 1), round(time.process_time() - cpu, 1)
    print(page_tables(runs))
    print(f"{wall} s wall, {cpu_s} s CPU, load {load()}")
    if args.results:
        write_results(args.results, "world", runs, seeds=args.seeds, grasp_seeds=args.grasp_seeds, episodes=n, wall_s=wall, cpu_s=cpu_s)


if __name__ == "__main__":
    main()
