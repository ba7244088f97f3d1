"""guided's ranking on fixed training data: the same training episodes (random after 50,
active after 20; cached), M learned once, then ``guided`` on the 50 evaluation scenes in four
forms: the first guided (F's mean less its std at the candidate), F's data range only, the robust
ranking only, and both (today's default). Only the sampler differs between the columns, so the
differences are the ranking's, not the training's. Prints a Markdown table (median [range] of
successes over the seeds, and the sum).

    python bench/bench_guided_ranking.py [--seeds 0-4] [--scenarios drawer_handle,fridge_handle,pull_cup]
        [--workers 2] [--world floating] [--out runs/bench_guided_ranking]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.common import seeds_of, spread  # noqa: E402
from execplain.sim.scenarios import DEFAULT_WORLD, WORLD_NAMES  # noqa: E402

FORMS: dict[str, dict[str, object]] = {
    "first guided": {"robust_step": 0.0, "within_data": False},
    "data range only": {"robust_step": 0.0, "within_data": True},
    "robust only": {"within_data": False},
    "both (default)": {},
}
TRAINING = (("random", 50), ("active", 20))


def training(scenario: str, seed: int, acq: str, n: int, workers: int, out: Path, world: str) -> list[dict]:
    """The training experiences of one run (``sim.collect``: the experiment's random or active
    training episodes in ``world``), cached as JSON in ``out``."""
    name = f"{scenario}-{acq}-{n}-{seed}.json"
    path = out / (name if world == "floating" else f"{world}-{name}")  # the floating world's caches keep their names
    if path.exists():
        return json.loads(path.read_text())
    from execplain.sim.collect import collect  # deferred: `--help` starts without it

    experiences = collect(scenario, n, sampler=acq, seed=seed, workers=workers, world=world).experiences
    path.write_text(json.dumps(experiences) + "\n")
    return experiences


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="0-4")
    ap.add_argument("--scenarios", default="drawer_handle,fridge_handle,pull_cup")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--world", default=DEFAULT_WORLD, choices=WORLD_NAMES, help=f"the simulated world (default {DEFAULT_WORLD})")
    ap.add_argument("--out", default="runs/bench_guided_ranking")
    args = ap.parse_args()
    from tqdm import tqdm  # deferred: `--help` starts without it

    # deferred: `--help` starts without it
    from execplain.reasoning.model import learn_model
    from execplain.rules.spec import load_action
    from execplain.sim.scenarios import scenario as get_scenario
    from execplain.sim.trials import run_trials, sampled_trials, start_episode_runner

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = seeds_of(args.seeds)
    scenarios = args.scenarios.split(",")
    pool = start_episode_runner(workers=args.workers)
    rows = []
    try:
        bar = tqdm(total=len(scenarios) * len(TRAINING) * len(seeds), desc="runs", unit="run")
        for scenario in scenarios:
            entry = get_scenario(scenario)
            spec = load_action(entry.action)
            for acq, n in TRAINING:
                counts: dict[str, list[int]] = {form: [] for form in FORMS}
                for seed in seeds:
                    model = learn_model(spec, training(scenario, seed, acq, n, args.workers, out, args.world), object_name=entry.object)
                    for form, options in FORMS.items():
                        trials, _ = sampled_trials(
                            model, scenario, seed, 50, phase="guided", scene_phase="eval", options=options, world=args.world
                        )
                        counts[form].append(sum(e.success for e in run_trials(trials, pool)))
                    bar.update(1)
                rows.append((scenario, f"{acq} after {n}", counts))
        bar.close()
    finally:
        if pool is not None:
            pool.shutdown()
    print(f"\nguided successes of 50 evaluation scenes in the {args.world} world, seeds {args.seeds}: median [range] (sum)\n")
    print("| scenario | training | " + " | ".join(FORMS) + " |")
    print("|---|---|" + "---:|" * len(FORMS))
    for scenario, training_label, counts in rows:
        print(f"| {scenario} | {training_label} | " + " | ".join(f"{spread(v)} ({sum(v)})" for v in counts.values()) + " |")


if __name__ == "__main__":
    main()
