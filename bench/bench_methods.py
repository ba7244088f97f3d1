"""The paper's experiments over several seeds with all four methods: before learning,
R- opt, R+ opt (the paper's Algorithm 2) and guided (execplain's default), median and range of
successes and severe failures per method, the paper's Tables I-II beside them, and how often a
method could not sample in a scene (``sampling_fallbacks``), and per seed whether the paper's
ordering holds (R+ >= R- > before, guided >= R-; fewer severe failures than before learning).
Each run also keeps guided's learning curve (``--curve-every``; 0: none) and how many guided
samples lie outside the per-parameter range of that run's training experiences. Prints a
Markdown table; ``--results`` is rewritten after every run (an interrupted benchmark keeps
the runs it finished).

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
    ap.add_argument("--curve-every", type=int, default=10, help="guided's learning curve after every N training episodes (0: none)")
    ap.add_argument("--curve-eval", type=int, default=20, help="evaluation scenes per learning-curve point")
    args = ap.parse_args()
    seeds = seeds_of(args.seeds)
    from tqdm import tqdm  # deferred: `--help` starts without it

    rows = []
    started = time.perf_counter()
    jobs = [(sc, s) for sc in args.scenarios.split(",") for s in seeds]
    results: dict[str, list] = {}
    for scenario, seed in tqdm(jobs, desc="experiments", unit="run"):
        results.setdefault(scenario, []).append(
            run_experiment(
                scenario,
                ExperimentSettings(
                    seed=seed, workers=args.workers, world=args.world, curve_block=args.curve_every or None, curve_eval=args.curve_eval
                ),
                snapshots=False,
            )
        )
        if args.results:  # after every run: an interrupted benchmark keeps what it finished
            write_results(
                args.results, "methods", [run_record(r) for rs in results.values() for r in rs], world=args.world, seeds=args.seeds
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
        paper = ", ".join(str(PAPER[scenario][m]) for m in ("before", "r_minus", "r_plus")) if scenario in PAPER else "-"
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
                + f"; severe {' / '.join(str(r.counts[m]['severe']) for m in METHODS)}"
                + f"; noise {noise:.2g}; fallbacks {r.fallbacks}; ordering {'holds' if papers_ordering(r.counts) else 'BROKEN'}"
                + f"; curve {[p['successes'] for p in r.learning_curve]} falls {curve_falls(run_record(r)['learning_curve'])}"
                + f"; guided outside the training range {run_record(r)['guided_outside_range']}"
            )


def run_record(r: Any) -> dict[str, Any]:
    """One experiment's figures as a results file keeps them: counts, fallbacks, guided's learning
    curve (successes per point) and its samples outside the training experiences' range."""
    return {
        "scenario": r.scenario,
        "seed": r.seed,
        "counts": r.counts,
        "fallbacks": r.fallbacks,
        "learning_curve": [{"episodes": p["episodes"], "successes": p["successes"], "severe": p["severe"]} for p in r.learning_curve],
        "guided_outside_range": outside_training_range(r.train, r.evaluation["guided"]),
    }


def outside_training_range(train: list[Any], episodes: list[Any]) -> int:
    """How many of ``episodes`` have a parameter outside the lowest-highest range of the training
    experiences' (per parameter)."""
    names = list(train[0].experience["parameters"])
    tried = [[e.experience["parameters"][n] for e in train] for n in names]
    low, high = [min(v) for v in tried], [max(v) for v in tried]
    return sum(any(not lo <= e.experience["parameters"][n] <= hi for n, lo, hi in zip(names, low, high)) for e in episodes)


def curve_falls(curve: list[dict[str, Any]], most: int = 2) -> list[tuple[int, int]]:
    """(episodes, drop) where guided's learning curve falls by more than ``most`` successes from the previous point."""
    return [(b["episodes"], a["successes"] - b["successes"]) for a, b in zip(curve, curve[1:]) if a["successes"] - b["successes"] > most]


def page_table(runs: list[dict[str, Any]]) -> str:
    """docs/experiments.md's table: median [range] of successes per method, median severe failures,
    sampling fallbacks (R+ / guided, all seeds), guided's learning curve (median successes per
    point, where the runs kept it) and the paper's Tables I-II, one row per scenario in the order
    the runs came."""
    by: dict[str, list[dict[str, Any]]] = {}
    for r in runs:
        by.setdefault(r["scenario"], []).append(r)
    lines = [
        "| scenario | before learning | R- opt | R+ opt | guided | severe: before / R- / R+ / guided "
        "| fallbacks: R+ / guided | guided curve | paper: before / R- / R+ |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for scenario, rs in by.items():
        cells = [spread([r["counts"][m]["successes"] for r in rs]) for m in METHODS]
        cells[METHODS.index("guided")] = "**{}** {}".format(*cells[METHODS.index("guided")].split(" ", 1))  # execplain's column in bold
        severe = " / ".join(f"{statistics.median([r['counts'][m]['severe'] for r in rs]):g}" for m in METHODS)
        fallbacks = " / ".join(str(sum(r["fallbacks"].get(m, 0) for r in rs)) for m in ("r_plus", "guided"))
        curves = [r.get("learning_curve") or [] for r in rs]
        curve = "-"
        if all(curves) and len({len(c) for c in curves}) == 1:
            curve = " ".join(f"{statistics.median([c[k]['successes'] for c in curves]):g}" for k in range(len(curves[0])))
        paper = " / ".join(str(PAPER[scenario][m]) for m in ("before", "r_minus", "r_plus")) if scenario in PAPER else "-"
        lines.append(f"| {scenario} | " + " | ".join(cells) + f" | {severe} | {fallbacks} | {curve} | {paper} |")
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
