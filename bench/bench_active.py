"""Active against random acquisition of training episodes: for each scenario and seed,
Algorithm 1 with 50 training episodes by each strategy, the learning curve of ``guided`` (after
every 10 episodes, on the same 50 evaluation scenes) and the severe failures during training.
Prints Markdown tables and the targets' verdicts; writes the plot learning_curves.png and one
JSON per run (re-used by a second call unless --fresh).

    python bench/bench_active.py [--seeds 0-4] [--scenarios drawer_handle,fridge_handle,pull_cup] [--workers 2]
        [--criterion ucb|straddle|std|alternate|ei|staged] [--kappa K] [--set NAME=VALUE ...]
        [--out runs/bench_active] [--fresh]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dataclasses import (
    fields,  # noqa: E402
    replace,  # noqa: E402
)

from bench.active_variants import RESEARCH_FIELDS, ResearchSettings  # noqa: E402
from bench.common import seeds_of, spread  # noqa: E402
from execplain.reasoning.acquire import AcquisitionSettings, default_settings  # noqa: E402
from execplain.rules.errors import LearningError  # noqa: E402
from execplain.sim.curve_plot import plot_learning_curves  # noqa: E402
from execplain.sim.scenarios import DEFAULT_WORLD, WORLD_NAMES  # noqa: E402
from execplain.sim.scenarios import scenario as get_scenario  # noqa: E402

ACQUISITIONS = ("random", "active")


def overrides_of(args: argparse.Namespace) -> dict[str, object]:
    """--set NAME=VALUE pairs as AcquisitionSettings fields (numbers, true/false or words)."""
    out: dict[str, object] = {}
    for item in args.set:
        name, _, text = item.partition("=")
        value: object = {"true": True, "false": False}.get(text.lower(), text)
        if isinstance(value, str):
            try:
                value = int(text)
            except ValueError:
                try:
                    value = float(text)
                except ValueError:
                    pass
        out[name] = value
    return out


def settings_of(scenario: str, args: argparse.Namespace) -> AcquisitionSettings:
    """--criterion/--kappa, or with auto the measured default of the scenario's action kind; then --set."""
    if args.criterion != "auto":
        base = AcquisitionSettings(criterion=args.criterion, kappa=args.kappa)
    else:
        base = default_settings(get_scenario(scenario).spec().kind)
    overrides = overrides_of(args)
    if any(name in overrides for name in RESEARCH_FIELDS):  # the README's measured, not adopted, variants
        base = ResearchSettings(**{f.name: getattr(base, f.name) for f in fields(base)})
    return replace(base, **overrides)  # type: ignore[arg-type]


def label_of(settings: AcquisitionSettings) -> str:
    """The settings that differ from AcquisitionSettings' defaults (the cache file's name)."""
    base = type(settings)()
    extra = "".join(
        f"-{name}{getattr(settings, name)}"
        for name in sorted(settings.__dataclass_fields__)
        if name not in ("criterion", "kappa") and getattr(settings, name) != getattr(base, name)
    )
    return settings.criterion + ("" if settings.kappa == 1.0 else f"-k{settings.kappa:g}") + extra


def run_one(scenario: str, acq: str, seed: int, args: argparse.Namespace) -> dict:
    """One experiment's curve and per-episode training labels, cached as JSON.

    A run whose training found no success has no model to learn (the experiment stops with a
    LearningError): its document has ``"error"`` and no curve, and its training labels come from
    the same training episodes run again alone (the same scenes, seeds and parameters), so that
    the training severe failures still count."""
    settings = settings_of(scenario, args)
    criterion = label_of(settings)
    name = f"{scenario}-{acq}-{criterion}-{seed}.json" if acq == "active" else f"{scenario}-{acq}-{seed}.json"
    if args.world != "floating":  # the floating world's caches keep their names
        name = f"{args.world}-{name}"
    path = Path(args.out) / name
    if path.exists() and not args.fresh:
        return json.loads(path.read_text())
    from execplain.sim.experiment import ExperimentSettings, run_experiment  # deferred: `--help` starts without it

    started = time.perf_counter()
    n_train = args.active_train if acq == "active" else args.train
    error = None
    try:
        experiment = ExperimentSettings(
            n_train=n_train,
            n_eval=args.eval,
            seed=seed,
            workers=args.workers,
            acquisition=acq,
            curve_block=args.block,
            acquisition_settings=settings,
            world=args.world,
        )
        r = run_experiment(scenario, experiment, snapshots=False)
        train, curve = [(e.success, e.severity) for e in r.train], r.learning_curve
    except LearningError as exc:  # no success in training: no model, no curve
        error, curve = str(exc), []
        train = [(e["success"], e["severity"]) for e in training_experiences(scenario, acq, seed, n_train, settings, args)]
    doc = {
        "scenario": scenario,
        "acquisition": acq,
        "seed": seed,
        "criterion": criterion if acq == "active" else None,
        "curve": curve,
        "train_success": [ok for ok, _ in train],
        "train_severe": [severity == "severe" for _, severity in train],
        "seconds": time.perf_counter() - started,
    }
    if error is not None:
        doc["error"] = error
    path.write_text(json.dumps(doc) + "\n")
    return doc


def training_experiences(scenario: str, acq: str, seed: int, n: int, settings: AcquisitionSettings, args: argparse.Namespace) -> list[dict]:
    """The experiment's training experiences of ``acq`` alone (what run_experiment runs first)."""
    if acq == "active":
        from execplain.sim.active import run_active_training  # deferred: `--help` starts without it

        return [e.experience for e in run_active_training(scenario, seed, n, settings=settings, world=args.world)]
    from execplain.sim.collect import collect  # deferred: `--help` starts without it

    return collect(scenario, n, sampler="random", seed=seed, workers=args.workers, world=args.world).experiences


def at(doc: dict, episodes: int) -> int | None:
    return next((p["successes"] for p in doc["curve"] if p["episodes"] == episodes), None)


def cell(docs: list[dict], episodes: int) -> str:
    """median [range] over the seeds with a model; runs without one (no training success) are counted beside."""
    learned = [d for d in docs if "error" not in d]
    values = [at(d, episodes) for d in learned]
    if None in values:  # beyond the curve
        return "-"
    missing = len(docs) - len(learned)
    if not values:
        return f"no model ({missing})"
    return spread(values) + (f" ({missing} no model)" if missing else "")  # type: ignore[arg-type]


def median_at(docs: list[dict], episodes: int) -> float:
    """The median guided successes after ``episodes`` over the runs with a model (nan: none had one)."""
    values = [v for v in (at(d, episodes) for d in docs) if v is not None]
    return statistics.median(values) if values else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-4")
    ap.add_argument("--scenarios", default="drawer_handle,fridge_handle,pull_cup")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--world", default=DEFAULT_WORLD, choices=WORLD_NAMES, help=f"the simulated world (default {DEFAULT_WORLD})")
    ap.add_argument("--train", type=int, default=50, help="training episodes of random")
    ap.add_argument("--active-train", type=int, default=30, help="training episodes of active (the curve stops there)")
    ap.add_argument("--eval", type=int, default=50)
    ap.add_argument("--block", type=int, default=10)
    ap.add_argument("--criterion", default="auto", help="auto: the default per action kind (straddle free, ucb constrained)")
    ap.add_argument("--kappa", type=float, default=1.0, help="the criterion's weight of F's std (with --criterion)")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="an AcquisitionSettings field for active, e.g. bootstrap=5, risk_cap=true, frame=sampler (repeatable)",
    )
    ap.add_argument("--active-at", type=int, default=20, help="episodes of active compared with all of random's")
    ap.add_argument("--out", default=str(ROOT / "runs" / "bench_active"))
    ap.add_argument("--fresh", action="store_true")
    ap.add_argument("--only", choices=ACQUISITIONS, default=None, help="run one strategy (fill the cache), print nothing")
    args = ap.parse_args()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    seeds = seeds_of(args.seeds)
    scenarios = args.scenarios.split(",")
    started = time.perf_counter()
    if args.only:
        for sc in scenarios:
            for s in seeds:
                run_one(sc, args.only, s, args)
        return
    runs = {sc: {acq: [run_one(sc, acq, s, args) for s in seeds] for acq in ACQUISITIONS} for sc in scenarios}
    n, k = args.train, args.active_at
    print(
        f"\nseeds {seeds[0]}-{seeds[-1]} (criterion {args.criterion}), median [range]; guided successes of {args.eval} "
        f"evaluation scenes; {time.perf_counter() - started:.0f} s in all\n"
    )
    points = [p["episodes"] for p in runs[scenarios[0]]["random"][0]["curve"]]
    print("| scenario | acquisition | " + " | ".join(f"guided after {e}" for e in points) + " | training successes | training severe |")
    print("|---" * (len(points) + 4) + "|")
    for sc in scenarios:
        for acq in ACQUISITIONS:
            docs = runs[sc][acq]
            cells = [cell(docs, e) for e in points]
            print(
                f"| {sc} | {acq} | " + " | ".join(cells) + f" | {spread([sum(d['train_success']) for d in docs])} | "
                f"{spread([sum(d['train_severe']) for d in docs])} |"
            )
    m = args.active_train
    print(
        f"\ntargets: active with {k} episodes >= random with {n} (median guided successes); severe failures in training "
        f"at most half of random's, read (a) active's {k} against random's {n}-episode protocol and (b) per equal number "
        f"of episodes ({k} vs {k}, {m} vs {m})\n"
    )
    print(
        f"| scenario | random@{n} guided | active@{k} guided | met | random severe in {k} / {m} / {n} | active severe in {k} / {m} "
        f"| met (a) {k} vs {n} | met (b) equal episodes |"
    )
    print("|---" * 8 + "|")
    for sc in scenarios:
        rnd, act = runs[sc]["random"], runs[sc]["active"]
        g_r, g_a = median_at(rnd, n), median_at(act, k)
        sev_r = [statistics.median(sum(d["train_severe"][:e]) for d in rnd) for e in (k, m, n)]
        sev_a = [statistics.median(sum(d["train_severe"][:e]) for d in act) for e in (k, m)]
        met_a = sev_a[0] <= sev_r[2] / 2
        met_b = sev_a[0] <= sev_r[0] / 2 and sev_a[1] <= sev_r[1] / 2
        print(
            f"| {sc} | {g_r:g} | {g_a:g} | {'yes' if g_a >= g_r else 'NO'} | "
            + " / ".join(f"{v:g}" for v in sev_r)
            + " | "
            + " / ".join(f"{v:g}" for v in sev_a)
            + f" | {'yes' if met_a else 'NO'} | {'yes' if met_b else 'NO'} |"
        )
    print("\nper seed (guided successes along the curve; training severe):")
    for sc in scenarios:
        for acq in ACQUISITIONS:
            for d in runs[sc][acq]:
                curve = "/".join(str(p["successes"]) for p in d["curve"]) or f"no model ({d.get('error', '')})"
                print(
                    f"  {sc} {acq} seed {d['seed']}: {curve}; training successes {sum(d['train_success'])}, "
                    f"severe {sum(d['train_severe'])}; {d['seconds']:.0f} s"
                )
    print("\ncriteria measured (every cached active run; the default is the auto one above):\n")
    print("| scenario | criterion | seeds | guided after 10 | 20 | 30 | training severe in 20 | training successes in 20 |")
    print("|---" * 8 + "|")
    prefix = "" if args.world == "floating" else f"{args.world}-"
    for sc in scenarios:
        found = sorted({f.name[len(prefix + sc) + 8 :].rsplit("-", 1)[0] for f in Path(args.out).glob(f"{prefix}{sc}-active-*.json")})
        for crit in found:
            docs = [json.loads(f.read_text()) for f in sorted(Path(args.out).glob(f"{prefix}{sc}-active-{crit}-[0-9]*.json"))]
            docs = [d for d in docs if d["seed"] in seeds]
            if docs:
                print(
                    f"| {sc} | {crit} | {','.join(str(d['seed']) for d in docs)} | {cell(docs, 10)} | {cell(docs, 20)} | "
                    f"{cell(docs, 30)} | {spread([sum(d['train_severe'][:20]) for d in docs])} | "
                    f"{spread([sum(d['train_success'][:20]) for d in docs])} |"
                )
    plot = Path(args.out) / "learning_curves.png"
    curves = {sc: {acq: [d["curve"] for d in runs[sc][acq] if d["curve"]] for acq in ACQUISITIONS} for sc in scenarios}
    plot_learning_curves(
        {sc: by_acq for sc, by_acq in curves.items() if any(by_acq.values())},
        plot,
        f"guided successes after n training episodes (seeds {seeds[0]}-{seeds[-1]}; band: range)",
    )
    print(f"\nwrote {plot}")


if __name__ == "__main__":
    main()
