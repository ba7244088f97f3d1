"""Benchmark of explanations and diagnosis: median and p99 latency over 1,000 calls of
explain (rejected sample, with counterfactual), diagnosis by violation and by falsification, on
a drawer-handle model learned from n = 50 experiences. Run with ``python bench/bench_explain.py [--calls 1000]``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from execplain.reasoning.diagnose import diagnose  # noqa: E402
from execplain.reasoning.explain import explain  # noqa: E402
from execplain.reasoning.model import learn_model  # noqa: E402
from execplain.rules.spec import load_action  # noqa: E402
from tests.synthetic import grasp_experiences  # noqa: E402

CONTEXT = {"handle_min": [0.70, -0.15, 0.69], "handle_max": [0.72, 0.15, 0.71]}


def latency(fn, calls: int) -> tuple[float, float]:
    times = np.empty(calls)
    for i in range(calls):
        t = time.perf_counter()
        fn(i)
        times[i] = time.perf_counter() - t
    return float(np.median(times) * 1e3), float(np.percentile(times, 99) * 1e3)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=1000, help="calls per row (default 1000)")
    n_calls = ap.parse_args().calls
    model = learn_model(load_action("grasp_handle"), grasp_experiences(50, seed=7))
    rng = np.random.default_rng(0)
    rejected = rng.uniform(-0.3, 0.3, (n_calls, 3))
    rows = [
        (
            "explain (random params, mostly rejected, with fix)",
            lambda i: explain(model, CONTEXT, dict(zip(("dx", "dy", "dz"), rejected[i]))),
            n_calls,
            2.0,
        ),
        ("explain (accepted)", lambda i: explain(model, CONTEXT, {"dx": -0.12, "dy": 0.0, "dz": 0.0}), n_calls, 2.0),
        (
            "diagnose by violation (repairs + correction)",
            lambda i: diagnose(model, CONTEXT, {"dx": 0.0, "dy": float(rejected[i, 1]) / 10, "dz": 0.0}, seed=i),
            n_calls,
            5.0,
        ),
        (
            "diagnose by falsification (20 repetitions)",
            lambda i: diagnose(model, CONTEXT, {"dx": -0.1, "dy": float(rejected[i, 1]) / 10, "dz": 0.0}, seed=i),
            n_calls,
            200.0,
        ),
    ]
    print(f"execplain explanation/diagnosis latency, drawer-handle model, n = 50, {n_calls:,} calls each")
    print(f"{'call':<52} {'median ms':>10} {'p99 ms':>8} {'target ms':>10}")
    for label, fn, calls, target in rows:
        fn(0)
        med, p99 = latency(fn, calls)
        print(f"{label:<52} {med:>10.2f} {p99:>8.2f} {target:>10.0f}")


if __name__ == "__main__":
    main()
