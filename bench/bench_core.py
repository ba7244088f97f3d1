"""Benchmark of the execution-model core: sampler throughput (r_plus, guided, the first guided)
against the paper's one-candidate-per-iteration loop on the same model in the same run,
verification cost per candidate, learn time, CLI start-up. Prints its figures; run with
``python bench/bench_core.py [--sizes 50,1000]``."""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from execplain.reasoning.model import learn_model  # noqa: E402
from execplain.reasoning.sample import candidate_centres, sample_parameters  # noqa: E402
from execplain.reasoning.samplers import Algorithm2, Guided  # noqa: E402
from execplain.reasoning.verify import Checker  # noqa: E402
from execplain.rules.experiences import parse_context  # noqa: E402
from execplain.rules.relations import environment, ground  # noqa: E402
from execplain.rules.spec import load_action  # noqa: E402
from tests.synthetic import grasp_experiences  # noqa: E402

CONTEXT = {"handle_min": [0.70, -0.15, 0.69], "handle_max": [0.72, 0.15, 0.71]}


def paper_loop(model, context, count, tau=0.5, seed=0):
    """The paper's Algorithm 2 as published: per draw one sklearn GP predict at x_hat and one check."""
    # deferred: `--help` starts without it
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel

    sm = model.success_model
    gpr = GaussianProcessRegressor(
        ConstantKernel(sm.constant, "fixed") * RBF(sm.length_scale, "fixed"), alpha=sm.noise, optimizer=None
    ).fit(sm.X, sm.y)
    spec = model.spec
    ctx = parse_context(spec, context)
    centres = candidate_centres(model, 0, None, tau, None)
    checker = model.checker()
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        x_hat = sm.X[centres[rng.integers(centres.size)]]
        _, std = gpr.predict(x_hat[None, :], return_std=True)  # one GP predict per draw
        x = rng.normal(x_hat, std[0])
        states = ground(spec, environment(spec, ctx, x[None, :]))
        if checker.check_one(states[0], 0).accepted:  # one check per draw
            out.append(x)
    return out


def rate(fn, count):
    t = time.perf_counter()
    fn(count)
    return count / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--sizes",
        default="50,1000",
        help="training-set sizes of the models, comma-separated; the first also times verification (default 50,1000)",
    )
    sizes = [int(n) for n in ap.parse_args().sizes.split(",")]
    spec = load_action("grasp_handle")
    print("execplain core benchmark (drawer-handle model, analytic teacher; 1 process)")
    print(
        f"{'n':>6} {'learn s':>8} {'paper loop /s':>14} {'r_plus /s':>10} {'ratio':>7} {'guided /s':>10} {'ratio':>7} "
        f"{'guided + F std /s':>18} {'first guided /s':>16}"
    )
    models = {}
    for n in sizes:
        exps = grasp_experiences(n, seed=7)
        t = time.perf_counter()
        model = learn_model(spec, exps)
        learn_s = time.perf_counter() - t
        models[n] = model
        for method in (Algorithm2(), Guided()):  # warm the verdict cache and the clingo program
            sample_parameters(model, CONTEXT, method, count=1000, seed=1)
        paper_loop(model, CONTEXT, 20)
        base = rate(lambda c: paper_loop(model, CONTEXT, c, seed=2), 300 if n == 1000 else 1000)
        ours = rate(lambda c: sample_parameters(model, CONTEXT, Algorithm2(), count=c, seed=3, predict=False), 100_000)
        guided = rate(lambda c: sample_parameters(model, CONTEXT, count=c, seed=3, predict=False), 50_000)
        with_f = rate(lambda c: sample_parameters(model, CONTEXT, count=c, seed=3), 20_000)
        first = rate(
            lambda c: sample_parameters(model, CONTEXT, Guided(robust_step=0.0, within_data=False), count=c, seed=3, predict=False), 50_000
        )
        print(
            f"{n:>6} {learn_s:>8.3f} {base:>14,.0f} {ours:>10,.0f} {ours / base:>6.0f}x {guided:>10,.0f} {guided / base:>6.0f}x "
            f"{with_f:>18,.0f} {first:>16,.0f}"
        )

    print(f"\nverification cost per candidate (grounding of eq. 8 + clingo check), drawer model n={sizes[0]}")
    model = models[sizes[0]]
    ctx = parse_context(spec, CONTEXT)
    rng = np.random.default_rng(0)
    for batch in (1_000, 10_000):
        P = rng.normal([-0.12, 0, 0], 0.08, (batch, 3))
        cold = Checker(spec, model.program)
        t = time.perf_counter()
        states = ground(spec, environment(spec, ctx, P))
        cold.check(states, np.zeros(batch, np.int8))
        cold_us = (time.perf_counter() - t) / batch * 1e6
        reps = 20
        t = time.perf_counter()
        for _ in range(reps):
            states = ground(spec, environment(spec, ctx, P))
            cold.check(states, np.zeros(batch, np.int8))
        warm_us = (time.perf_counter() - t) / reps / batch * 1e6
        print(
            f"  batch {batch:>6}: {cold_us:6.2f} us/candidate cold (new Control, {cold.solves} distinct states solved), {warm_us:6.2f} us warm"
        )

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "m.json"
        path.write_text(json.dumps(models[sizes[0]].to_json()))
        exe = [sys.executable, "-m", "execplain.service.cli"]
        times = {}
        for label, args in [
            ("--help", ["--help"]),
            ("check", ["check", str(path), "--context", json.dumps(CONTEXT), "--parameters", '{"dx":-0.12,"dy":0,"dz":0}']),
        ]:
            runs = []
            for _ in range(5):
                t = time.perf_counter()
                subprocess.run(exe + args, check=True, capture_output=True, cwd=ROOT)
                runs.append(time.perf_counter() - t)
            times[label] = statistics.median(runs)
        print(f"\nCLI start-up (median of 5): execplain --help {times['--help']:.2f} s, execplain check {times['check']:.2f} s")


if __name__ == "__main__":
    main()
