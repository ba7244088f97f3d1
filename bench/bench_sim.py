"""Benchmark of the simulation (issue 4): episodes per second per worker, and the wall time of a
full default experiment (50 training + 3 x 50 evaluation episodes) with 1 and 2 workers.

    python bench/bench_sim.py [--scenarios drawer_handle fridge_handle pull_cup] [--episodes 40]
"""
from __future__ import annotations

import argparse
import time

from sim.experiment import run_experiment
from sim.protocol import make_trial, run_trial
from sim.scenarios import SCENARIO_NAMES as SCENARIOS


def episodes_per_second(scenario: str, n: int) -> tuple[float, float]:
    """(episodes per wall second, mean CPU seconds per episode) in this process."""
    trials = [make_trial(scenario, 123, "train", i) for i in range(n)]
    run_trial(trials[0])  # connect and warm the URDF cache
    start = time.perf_counter()
    cpu = sum(run_trial(t).diagnostics["cpu_s"] for t in trials)
    return n / (time.perf_counter() - start), cpu / n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="+", default=list(SCENARIOS), choices=SCENARIOS)
    parser.add_argument("--episodes", type=int, default=40, help="episodes for the per-worker rate")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(f"{'scenario':<15}{'episodes/s/worker':>19}{'ms CPU/episode':>16}{'1 worker [s]':>14}{'2 workers [s]':>15}  R+ successes")
    for scenario in args.scenarios:
        rate, cpu = episodes_per_second(scenario, args.episodes)
        walls = []
        for workers in (1, 2):
            start = time.perf_counter()
            result = run_experiment(scenario, seed=args.seed, workers=workers, snapshots=False)
            walls.append(time.perf_counter() - start)
        print(f"{scenario:<15}{rate:>19.1f}{cpu * 1000:>16.1f}{walls[0]:>14.2f}{walls[1]:>15.2f}  {result.counts['r_plus']['successes']}/50")


if __name__ == "__main__":
    main()
