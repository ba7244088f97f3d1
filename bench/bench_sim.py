"""Benchmark of the simulation, per world: CPU per episode (and, in a world with a camera, per
perception), episodes per second per worker, and the wall time of a full default experiment
(50 training + 4 x 50 evaluation episodes) with 1 and 2 workers.

    python bench/bench_sim.py [--worlds floating panda] [--scenarios drawer_handle pull_cup] [--episodes 40]
        [--no-experiments]

The panda world's target: at most 150 ms CPU per episode at the median, an experiment within 60 s
on 2 workers. The load average is printed beside every row (the figures depend on it).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from execplain.sim.experiment import run_experiment
from execplain.sim.protocol import make_trial, run_trial
from execplain.sim.scenarios import SCENARIO_NAMES as SCENARIOS
from execplain.sim.scenarios import WORLD_NAMES


def episodes_per_second(scenario: str, n: int, world: str) -> tuple[float, float, float, float]:
    """(episodes per wall second, median and mean CPU seconds per episode, mean CPU seconds to
    make a trial, i.e. to perceive its scene) in this process."""
    run_trial(make_trial(scenario, 123, "train", n, world=world))  # connect, load the robot, warm the URDF cache
    start_cpu = time.process_time()
    trials = [make_trial(scenario, 123, "train", i, world=world) for i in range(n)]
    perceive = (time.process_time() - start_cpu) / n
    start = time.perf_counter()
    cpu = [run_trial(t).diagnostics["cpu_s"] for t in trials]
    return n / (time.perf_counter() - start), statistics.median(cpu), statistics.fmean(cpu), perceive


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", nargs="+", default=list(WORLD_NAMES), choices=WORLD_NAMES)
    parser.add_argument("--scenarios", nargs="+", default=list(SCENARIOS), choices=SCENARIOS)
    parser.add_argument("--episodes", type=int, default=40, help="episodes for the per-worker rate")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-experiments", action="store_true", help="only the per-episode figures")
    args = parser.parse_args()
    print(
        f"{'world':<9}{'scenario':<21}{'ms CPU/episode median':>22}{'mean':>7}{'ms CPU/perception':>18}{'episodes/s/worker':>19}"
        f"{'1 worker [s]':>14}{'2 workers [s]':>15}  guided successes  load"
    )
    for world in args.worlds:
        for scenario in args.scenarios:
            rate, median, cpu, perceive = episodes_per_second(scenario, args.episodes, world)
            walls, guided = [], "-"
            if not args.no_experiments:
                for workers in (1, 2):
                    start = time.perf_counter()
                    result = run_experiment(scenario, seed=args.seed, workers=workers, snapshots=False, world=world)
                    walls.append(time.perf_counter() - start)
                guided = f"{result.counts['guided']['successes']}/50"
            wall_text = "".join(f"{w:>{k}.2f}" for w, k in zip(walls, (14, 15))) if walls else f"{'-':>14}{'-':>15}"
            load = " ".join(f"{v:.2f}" for v in os.getloadavg())
            print(
                f"{world:<9}{scenario:<21}{median * 1000:>22.1f}{cpu * 1000:>7.1f}{perceive * 1000:>18.1f}{rate:>19.1f}{wall_text}"
                f"  {guided:>16}  {load}",
                flush=True,
            )


if __name__ == "__main__":
    main()
