"""What training data the paper's F needs to serve pulling after 20 episodes (a
diagnostic, not a strategy): 20 training pulls on the random protocol's scenes at durations set
with the simulator's knowledge of the optimal duration (distance / PULL_SPEED), then M = (R, F)
learned as usual and ``guided`` on the 50 evaluation scenes. Prints guided successes per design
and seed, the fallbacks, and F's learned length scale along its duration feature (the offset from the nominal pull time) and noise.

    python bench/bench_pull_designs.py [--seeds 0-4] [--train 20] [--designs optimum,near,bracket3,bracket4] [--world floating]
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

# offsets (s) from the optimal duration, cycled over the training episodes ("near": uniform +-0.25 s)
DESIGNS = {"optimum": (0.0,), "bracket3": (0.0, -0.6, 0.6), "bracket4": (0.0, 0.0, -0.6, 0.6)}


def durations(design: str, optimal: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The training durations of ``design`` for scenes with these optimal durations."""
    if design == "near":
        return np.maximum(0.0, optimal + rng.uniform(-0.25, 0.25, optimal.size))
    cycle = np.asarray(DESIGNS[design])
    return np.maximum(0.0, optimal + cycle[np.arange(optimal.size) % cycle.size])


def main() -> None:
    # deferred: `--help` starts without them
    from execplain.reasoning.model import learn_model
    from execplain.rules.errors import ExecplainError
    from execplain.rules.spec import load_action
    from execplain.sim.executors import PULL_SPEED
    from execplain.sim.protocol import make_trial, prepare_scene
    from execplain.sim.scenarios import DEFAULT_WORLD, WORLD_NAMES
    from execplain.sim.trials import count_outcomes, run_trials, sampled_trials

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-4")
    ap.add_argument("--train", type=int, default=20)
    ap.add_argument("--designs", default="optimum,near,bracket3,bracket4")
    ap.add_argument("--world", default=DEFAULT_WORLD, choices=WORLD_NAMES, help=f"the simulated world (default {DEFAULT_WORLD})")
    args = ap.parse_args()
    a, _, b = args.seeds.partition("-")
    seeds = list(range(int(a), int(b or a) + 1))
    spec = load_action("pull")
    print(
        f"| design | guided after {args.train} (seeds {seeds[0]}-{seeds[-1]}) | per seed | fallbacks | F's duration-offset length scale (s) | noise |"
    )
    print("|---|---|---|---|---|---|")
    for design in args.designs.split(","):
        got, fbs, ls, noise = [], [], [], []
        for seed in seeds:
            contexts = [prepare_scene("pull_cup", seed, "train", i, args.world)[1] for i in range(args.train)]
            optimal = np.array([max(0.0, c["object_position"][0] - c["goal_position"][0]) / PULL_SPEED for c in contexts])
            d = durations(design, optimal, np.random.default_rng(seed))
            train = run_trials(
                [
                    make_trial("pull_cup", seed, "train", i, parameters={"duration": round(float(v), 4)}, world=args.world)
                    for i, v in enumerate(d)
                ]
            )
            try:
                model = learn_model(spec, [e.experience for e in train], object_name="cup")
                trials, missing = sampled_trials(model, "pull_cup", seed, 50, phase="guided", scene_phase="eval", world=args.world)
                fb = len(missing)
                ls.append(float(model.success_model.length_scale[-1]))
                noise.append(float(model.success_model.noise))
            except ExecplainError:  # no success in a mode: the training sampler everywhere
                trials, fb = [make_trial("pull_cup", seed, "guided", i, scene_phase="eval", world=args.world) for i in range(50)], 50
            got.append(count_outcomes(run_trials(trials))["successes"])
            fbs.append(fb)
        print(
            f"| {design} | {statistics.median(got):g} [{min(got)}-{max(got)}] | {', '.join(map(str, got))} | "
            f"{', '.join(map(str, fbs))} | {', '.join(f'{v:.2g}' for v in ls)} | {', '.join(f'{v:.2g}' for v in noise)} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
