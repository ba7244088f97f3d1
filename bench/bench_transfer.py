"""Transfer to objects never seen, over several seeds: before learning, guided with
the object's own 50-experience model, and the model transferred from the paper's scenarios
(learned in the same run, same seed), median [range] of successes out of 50; the ratios the
targets ask for (transferred / own >= 0.8, transferred / before >= 2); and, where two source
models exist, which one is better for the new object (each forced on the same 50 scenes) and
after how many executions the suitability updates settled on it (target: within 20).

    python bench/bench_transfer.py [--seeds 0-4] [--scenarios oven_handle,cabinet_door_handle,pull_mug,pull_bowl]
        [--world panda] [--sources pull_mug]

``--sources`` learns the source models from these scenarios instead of each scenario's registered
ones: a transfer between objects the registry does not pair (the mug to the bowl and back).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.common import seeds_of, spread  # noqa: E402
from execplain.reasoning.model import learn_model  # noqa: E402
from execplain.rules.errors import LearningError  # noqa: E402
from execplain.rules.relative import relative_experiences  # noqa: E402
from execplain.rules.spec import load_action  # noqa: E402
from execplain.sim.experiment import ExperimentSettings, run_experiment  # noqa: E402
from execplain.sim.protocol import make_trial  # noqa: E402
from execplain.sim.scenarios import DEFAULT_WORLD, NEW_SCENARIOS, WORLD_NAMES  # noqa: E402
from execplain.sim.scenarios import scenario as get_scenario
from execplain.sim.transfer_experiment import TRANSFER_ACTIONS, learn_sources, run_transfer_trials  # noqa: E402
from execplain.sim.trials import count_outcomes, run_trials  # noqa: E402

TIE = 5


def learn_from(sources: list[str], scenario: str, seed: int, world: str) -> tuple[dict, dict]:
    """learn_sources with the given source scenarios (the registry's transfer units and seeds)."""
    spec = load_action(TRANSFER_ACTIONS[get_scenario(scenario).action])
    models, training = {}, {}
    for source in sources:
        episodes = run_trials([make_trial(source, seed, "train", i, world=world) for i in range(50)])
        obj = get_scenario(source).object
        experiences = relative_experiences(spec, [e.experience for e in episodes])
        models[obj] = learn_model(spec, experiences, object_name=obj, metadata={"scenario": source, "seed": seed})
        training[source] = count_outcomes(episodes)
    return models, training


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-4")
    ap.add_argument("--scenarios", default=",".join(NEW_SCENARIOS))
    ap.add_argument("--world", default=DEFAULT_WORLD, choices=WORLD_NAMES, help=f"the simulated world (default {DEFAULT_WORLD})")
    ap.add_argument("--sources", default=None, help="source scenarios, comma-separated, instead of each scenario's registered ones")
    args = ap.parse_args()
    seeds = seeds_of(args.seeds)
    started = time.perf_counter()
    rows: dict[str, list[dict]] = {}
    for scenario in args.scenarios.split(","):
        for seed in seeds:
            t0 = time.perf_counter()
            try:
                settings = ExperimentSettings(seed=seed, world=args.world)
                own = run_experiment(scenario, settings, snapshots=False)
                if args.sources:
                    models, _ = learn_from(args.sources.split(","), scenario, seed, args.world)
                else:
                    models, _ = learn_sources(scenario, settings)
            except LearningError as exc:  # no training success, in the scenario or in a source: nothing to compare
                print(f"{scenario} seed {seed}: not measured ({exc}; {time.perf_counter() - t0:.0f} s)", flush=True)
                continue
            transfer = run_transfer_trials(scenario, models, settings)
            row = {
                "seed": seed,
                "before": own.counts["before"]["successes"],
                "own": own.counts["guided"]["successes"],
                "transfer": transfer.counts["successes"],
                "severe": transfer.counts["severe"],
                "own_severe": own.counts["guided"]["severe"],
                "source": transfer.counts["source"],
                "fallbacks": transfer.fallbacks,
                "own_fallbacks": own.fallbacks.get("guided", 0),
            }
            sources = tuple(args.sources.split(",")) if args.sources else get_scenario(scenario).sources
            if len(sources) > 1:
                forced = {
                    get_scenario(s).object: run_transfer_trials(scenario, models, settings, force=get_scenario(s).object).counts[
                        "successes"
                    ]
                    for s in sources
                }
                ranked = sorted(forced, key=lambda o: -forced[o])
                # a difference under TIE successes of 50 is within the scenes' noise: either source is right
                better = ranked[0] if forced[ranked[0]] - forced[ranked[1]] >= TIE else None
                row.update(forced=forced, better=better or "either (tie)", settled=transfer.settled_after(better) if better else 0)
            row["seconds"] = time.perf_counter() - t0
            rows.setdefault(scenario, []).append(row)
            print(
                f"{scenario} seed {seed}: "
                + ", ".join(f"{k}={v}" for k, v in row.items() if k != "seconds")
                + f" ({row['seconds']:.0f} s)",
                flush=True,
            )
    print(f"\nseeds {seeds[0]}-{seeds[-1]}, median [range] of successes out of 50; {time.perf_counter() - started:.0f} s in all\n")
    print(
        "| scenario | before learning | own model (guided) | transferred | transferred / own | transferred / before | severe (transferred) | source |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---|")
    for scenario, runs in rows.items():
        t = [r["transfer"] for r in runs]
        ratio_own = statistics.median(t) / max(statistics.median([r["own"] for r in runs]), 1)
        ratio_before = statistics.median(t) / max(statistics.median([r["before"] for r in runs]), 1)
        sources = sorted({r["source"] for r in runs})
        print(
            f"| {scenario} | {spread([r['before'] for r in runs])} | {spread([r['own'] for r in runs])} | {spread(t)} |"
            f" {ratio_own:.2f} | {ratio_before:.2f} | {spread([r['severe'] for r in runs])} | {', '.join(sources)} |"
        )
    two = {s: runs for s, runs in rows.items() if "forced" in runs[0]}
    if two:
        print(
            "\nChoosing between two source models (each forced on the same 50 scenes; settled = executions after which"
            f" every choice was the better one; a tie: the forced counts differ by less than {TIE}, either choice is right):\n"
        )
        print("| scenario | seed | forced successes | better | settled after |")
        print("|---|---:|---|---|---:|")
        for scenario, runs in two.items():
            for r in runs:
                forced = ", ".join(f"{o} {n}" for o, n in r["forced"].items())
                print(f"| {scenario} | {r['seed']} | {forced} | {r['better']} | {r['settled']} |")


if __name__ == "__main__":
    main()
