"""The paper's experiments over several seeds with all four methods: before learning,
R- opt, R+ opt (the paper's Algorithm 2) and guided (execplain's default), median and range of
successes and severe failures per method, the paper's Tables I-II beside them, and how often a
method could not sample in a scene (``sampling_fallbacks``), and per seed whether the paper's
ordering holds (R+ >= R- > before, guided >= R-; fewer severe failures than before learning).
Prints a Markdown table.

    python bench/bench_methods.py [--seeds 0-4] [--scenarios drawer_handle,fridge_handle,pull_cup] [--workers 2] [--world floating]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.common import seeds_of, spread, write_results  # noqa: E402
from execplain.sim.experiment import METHODS, MODEL_METHODS, ExperimentSettings, run_experiment  # noqa: E402
from execplain.sim.scenarios import DEFAULT_WORLD, WORLD_NAMES  # noqa: E402

PAPER = {  # Tables I and II of the paper (successes out of 50); the paper has no guided column
    "drawer_handle": {"before": 15, "r_minus": 34, "r_plus": 41},
    "fridge_handle": {"before": 14, "r_minus": 33, "r_plus": 44},
    "pull_cup": {"before": 7, "r_minus": 24, "r_plus": 38},
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-4")
    ap.add_argument("--scenarios", default="drawer_handle,fridge_handle,pull_cup")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--world", default=DEFAULT_WORLD, choices=WORLD_NAMES, help=f"the simulated world (default {DEFAULT_WORLD})")
    ap.add_argument("--results", help="write every run's counts to this JSON file (docs/results/: the pages' tables come from it)")
    args = ap.parse_args()
    seeds = seeds_of(args.seeds)
    from tqdm import tqdm  # deferred: `--help` starts without it

    rows = []
    started = time.perf_counter()
    jobs = [(sc, s) for sc in args.scenarios.split(",") for s in seeds]
    results: dict[str, list] = {}
    for scenario, seed in tqdm(jobs, desc="experiments", unit="run"):
        results.setdefault(scenario, []).append(
            run_experiment(scenario, ExperimentSettings(seed=seed, workers=args.workers, world=args.world), snapshots=False)
        )
    print(
        f"\n{args.world} world, seeds {seeds[0]}-{seeds[-1]}, median [range] of successes / severe failures out of 50; "
        f"{time.perf_counter() - started:.0f} s in all\n"
    )
    print(
        "| scenario | "
        + " | ".join(f"{m} successes" for m in METHODS)
        + " | "
        + " | ".join(f"{m} severe" for m in METHODS)
        + " | fallbacks ("
        + ", ".join(MODEL_METHODS)
        + ") | paper (before, R-, R+) |"
    )
    print("|---" * (2 * len(METHODS) + 3) + "|")
    for scenario, runs in results.items():
        succ = [spread([r.counts[m]["successes"] for r in runs]) for m in METHODS]
        sev = [spread([r.counts[m]["severe"] for r in runs]) for m in METHODS]
        fb = ", ".join(str(sum(r.fallbacks.get(m, 0) for r in runs)) for m in MODEL_METHODS)
        paper = ", ".join(str(PAPER[scenario][m]) for m in ("before", "r_minus", "r_plus"))
        rows.append(f"| {scenario} | " + " | ".join(succ) + " | " + " | ".join(sev) + f" | {fb} | {paper} |")
    print("\n".join(rows))
    runs = [run_record(r) for rs in results.values() for r in rs]
    print("\nthe results page's table:\n\n" + page_table(runs))
    if args.results:
        write_results(args.results, "methods", runs, world=args.world, seeds=args.seeds)
    print("\nper seed (successes before / R- / R+ / guided; learned noise; the paper's ordering):")
    for scenario, runs in results.items():
        for r in runs:
            noise = r.model_json["success_model"]["noise"]
            print(
                f"  {scenario} seed {r.seed}: "
                + " / ".join(str(r.counts[m]["successes"]) for m in METHODS)
                + f"; noise {noise:.2g}; fallbacks {r.fallbacks}; ordering {'holds' if papers_ordering(r.counts) else 'BROKEN'}"
            )


def run_record(r: Any) -> dict[str, Any]:
    """One experiment's figures as a results file keeps them."""
    return {"scenario": r.scenario, "seed": r.seed, "counts": r.counts, "fallbacks": r.fallbacks}


def page_table(runs: list[dict[str, Any]]) -> str:
    """docs/experiments.md's table: median [range] of successes per method, median severe failures,
    and the paper's Tables I-II, one row per scenario in the order the runs came."""
    by: dict[str, list[dict[str, Any]]] = {}
    for r in runs:
        by.setdefault(r["scenario"], []).append(r)
    lines = [
        "| scenario | before learning | R- opt | R+ opt | guided | severe: before / R- / R+ / guided | paper: before / R- / R+ |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for scenario, rs in by.items():
        cells = [spread([r["counts"][m]["successes"] for r in rs]) for m in METHODS]
        cells[METHODS.index("guided")] = "**{}** {}".format(*cells[METHODS.index("guided")].split(" ", 1))  # execplain's column in bold
        severe = " / ".join(f"{statistics.median([r['counts'][m]['severe'] for r in rs]):g}" for m in METHODS)
        paper = " / ".join(str(PAPER[scenario][m]) for m in ("before", "r_minus", "r_plus")) if scenario in PAPER else "-"
        lines.append(f"| {scenario} | " + " | ".join(cells) + f" | {severe} | {paper} |")
    return "\n".join(lines)


def papers_ordering(c: dict) -> bool:
    """Tables I-II's ordering at one seed: R+ >= R- > before, guided >= R-, and both Algorithm 2
    variants with fewer severe failures than the training sampler."""
    succ = {m: c[m]["successes"] for m in METHODS}
    return (
        succ["r_plus"] >= succ["r_minus"] > succ["before"]
        and succ["guided"] >= succ["r_minus"]
        and c["r_plus"]["severe"] < c["before"]["severe"]
        and c["r_minus"]["severe"] < c["before"]["severe"]
    )


if __name__ == "__main__":
    main()
