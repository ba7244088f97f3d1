"""One decision against one scikit-learn prediction, in the same process: one guided sample
(``count=1``), one explanation of a rejected grasp with its clingo-verified fix, and bulk guided
per sample, each divided by one ``GaussianProcessRegressor.predict(x, return_std=True)`` on one
point over the model's training points (kernel C(1.0, (0.1, 100)) * RBF(1.0, (1e-2, 1e2)), fitted
on F's training data). Drawer-handle model learned from experiences of the analytic teacher.

    python bench/bench_decision.py [--sizes 50,1000] [--calls 2000] [--rounds 5]

Each cell is the fastest of ``rounds`` rounds of the mean over ``calls`` calls (wall time, one
BLAS thread). Runs on trees without the strategy objects too (for a baseline against another
checkout: ``PYTHONPATH=/path/to/checkout python bench/bench_decision.py``)."""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import time  # noqa: E402
import warnings  # noqa: E402
from collections.abc import Callable  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

CONTEXT = {"handle_min": [0.70, -0.15, 0.69], "handle_max": [0.72, 0.15, 0.71]}


def per_call_us(fn: Callable[[int], Any], calls: int, rounds: int) -> float:
    """Microseconds per call: the fastest of ``rounds`` means over ``calls`` calls."""
    fn(0)
    best = float("inf")
    for r in range(rounds):
        t = time.perf_counter()
        for i in range(calls):
            fn(i)
        best = min(best, (time.perf_counter() - t) / calls * 1e6)
    return best


def one_point_predict(model: Any) -> Callable[[int], Any]:
    # deferred: `--help` starts without it
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF
    from sklearn.gaussian_process.kernels import ConstantKernel as C

    sm = model.success_model
    gpr = GaussianProcessRegressor(kernel=C(1.0, (0.1, 100)) * RBF(1.0, (1e-2, 1e2)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gpr.fit(sm.X, sm.y)
    x = sm.X[:1] + 0.01
    return lambda i: gpr.predict(x, return_std=True)


def samplers() -> tuple[Callable[..., Any], dict[str, Any]]:
    """(sample(model, count, seed, trace), kwargs for bulk) on this tree's API."""
    from execplain import reasoning  # deferred: `--help` starts without it

    if hasattr(reasoning, "Guided"):
        guided = reasoning.Guided()
        return (
            lambda model, count, seed, trace=False: reasoning.sample_parameters(model, CONTEXT, guided, count=count, seed=seed, trace=trace)
        ), {}
    return (lambda model, count, seed, trace=False: reasoning.sample_parameters(model, CONTEXT, count=count, seed=seed, trace=trace)), {}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="50,1000")
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    # deferred: `--help` starts without it
    from execplain.reasoning import explain, learn_model
    from execplain.rules.spec import load_action

    try:
        from tests.synthetic import grasp_experiences  # optional: tried at call time, absent on older checkouts
    except ImportError:  # a checkout from before the analytic teacher moved to the tests
        from execplain.sim.synthetic import grasp_experiences  # type: ignore[no-redef]

    sample, _ = samplers()
    spec = load_action("grasp_handle")
    rng = np.random.default_rng(0)
    print(
        f"one decision against one GaussianProcessRegressor.predict(x, return_std=True) on one point; "
        f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs"
    )
    print(
        f"{'n':>6} {'gpr predict us':>15} {'guided count=1 us':>18} {'ratio':>6} {'explain+fix us':>15} {'ratio':>6} "
        f"{'bulk guided us/sample':>22} {'samples/s':>10} {'ratio':>7}"
    )
    for n in (int(s) for s in args.sizes.split(",")):
        model = learn_model(spec, grasp_experiences(n, seed=7))
        sample(model, 1000, 1)  # warm the verdict cache
        grasps = []
        for row in rng.uniform(-0.3, 0.3, (400, 3)):
            params = dict(zip(("dx", "dy", "dz"), row.tolist()))
            e = explain(model, CONTEXT, params)
            if not e.accepted and e.counterfactual is not None and e.counterfactual.parameters is not None:
                grasps.append(params)
            if len(grasps) == 64:
                break
        gpr = per_call_us(one_point_predict(model), args.calls, args.rounds)
        one = per_call_us(lambda i: sample(model, 1, i), args.calls, args.rounds)
        why = per_call_us(lambda i: explain(model, CONTEXT, grasps[i % len(grasps)]), args.calls, args.rounds)
        bulk_count = 50_000
        bulk = per_call_us(lambda i: sample(model, bulk_count, i), 1, max(2, args.rounds // 2)) / bulk_count
        print(
            f"{n:>6} {gpr:>15.1f} {one:>18.1f} {one / gpr:>5.2f}x {why:>15.1f} {why / gpr:>5.2f}x {bulk:>22.2f} "
            f"{1e6 / bulk:>10,.0f} {gpr / bulk:>6.0f}:1"
        )


if __name__ == "__main__":
    main()
