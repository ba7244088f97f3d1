"""Benchmark of F and R at scale: learn, update, load + check, sample and explain at
n = 1,000, 10,000 and 100,000 analytic drawer grasps (tests/synthetic.py), against the exact GP
(scikit-learn's optimiser, as F below EXACT_MAX) at 2,000 in the same run, with held-out Brier
scores. Each learn and load runs in a fresh process so its peak memory (ru_maxrss) is its own.

    python bench/bench_scale.py [--sizes 1000 10000 100000] [--exact 2000]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CONTEXT = {"handle_min": [0.70, -0.15, 0.69], "handle_max": [0.72, 0.15, 0.71]}
GOOD = {"dx": -0.14, "dy": 0.02, "dz": 0.001}


def write_jsonl(path: Path, records: list) -> None:
    with open(path, "w") as fh:
        for r in records:
            fh.write(json.dumps(r) + "\n")


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def child(argv: list[str]) -> None:
    """One measurement in this (fresh) process; prints a JSON line."""
    what = argv[0]
    if what == "learn":
        from execplain.service.cli import main  # deferred: `--help` starts without it

        t = time.perf_counter()
        args = [argv[1], "--action", "grasp_handle", "--object", "drawer_handle", "--out", argv[2]]
        if len(argv) > 3:  # the exact GP at any size (the baseline)
            args += ["--max-exact", str(10**9)]

        with contextlib.redirect_stdout(io.StringIO()):
            rc = main(["learn", *args])
        print(json.dumps({"seconds": time.perf_counter() - t, "peak_mb": peak_mb(), "rc": rc}))
    elif what == "load":
        t = time.perf_counter()
        from execplain.service.commands.core import load_model  # deferred: `--help` starts without it

        model = load_model(argv[1])
        accepted = model.check(CONTEXT, GOOD).accepted
        print(json.dumps({"seconds": time.perf_counter() - t, "peak_mb": peak_mb(), "accepted": accepted}))


def run_child(*argv: str) -> dict:
    out = subprocess.run([sys.executable, __file__, "--child", *argv], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def latencies(model, repeats: int = 20) -> tuple[float, float]:
    """Median ms of one guided sample and of one explanation (warm: the checker is built first)."""
    model.sample(CONTEXT, count=1, seed=0)
    model.explain(CONTEXT, GOOD)
    s, e = [], []
    for i in range(repeats):
        t = time.perf_counter()
        model.sample(CONTEXT, count=1, seed=i)
        s.append(time.perf_counter() - t)
        t = time.perf_counter()
        model.explain(CONTEXT, {**GOOD, "dx": GOOD["dx"] + 0.001 * i})
        e.append(time.perf_counter() - t)
    return 1e3 * statistics.median(s), 1e3 * statistics.median(e)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    ap.add_argument("--exact", type=int, default=2000, help="size of the exact-GP baseline (0: none)")
    ap.add_argument("--child", nargs=argparse.REMAINDER)
    args = ap.parse_args()
    if args.child:
        child(args.child)
        return

    # deferred: `--help` starts without it
    from execplain.reasoning.model import ExecutionModel
    from execplain.reasoning.sparse import brier_score
    from execplain.reasoning.update import update_model
    from execplain.rules.experiences import parse_experiences
    from execplain.rules.relations import environment, features
    from execplain.rules.spec import load_action
    from tests.synthetic import grasp_experiences

    spec = load_action("grasp_handle")
    test = grasp_experiences(5000, seed=999)
    data = parse_experiences(spec, test, object_name="drawer_handle")
    X_test, y_test = features(spec, environment(spec, data.context, data.parameters)), data.success.astype(float)
    tmp = Path(tempfile.mkdtemp(prefix="bench_scale_"))
    rows = []

    def measure(n: int, exact: bool) -> dict:
        records = grasp_experiences(n + 1000, seed=n)
        write_jsonl(tmp / f"e{n}.jsonl", records[:n])
        model_path = tmp / f"m{n}{'x' if exact else ''}.json"
        learn = run_child("learn", str(tmp / f"e{n}.jsonl"), str(model_path), *(["exact"] if exact else []))
        load = run_child("load", str(model_path))
        model = ExecutionModel.from_json(json.loads(model_path.read_text()))
        t = time.perf_counter()
        updated = update_model(model, records[n:], refit="never")
        update_s = time.perf_counter() - t
        sample_ms, explain_ms = latencies(model)
        return {
            "n": n,
            "kind": model.success_model.kind,
            "learn_s": learn["seconds"],
            "learn_peak_mb": learn["peak_mb"],
            "file_mb": model_path.stat().st_size / 1e6,
            "update_1000_s": update_s,
            "load_check_s": load["seconds"],
            "load_peak_mb": load["peak_mb"],
            "sample_ms": sample_ms,
            "explain_ms": explain_ms,
            "brier": brier_score(model.success_model.predict_mean(X_test), y_test),
            "brier_updated": brier_score(updated.success_model.predict_mean(X_test), y_test),
        }

    base = measure(50, exact=True)
    rows.append(base)
    if args.exact:
        rows.append(measure(args.exact, exact=True))
    for n in args.sizes:
        rows.append(measure(n, exact=False))
    head = (
        f"{'n':>7} {'F':>6} {'learn s':>8} {'peak MB':>8} {'file MB':>8} {'update+1k s':>11} {'load+check s':>12} "
        f"{'sample ms':>9} {'explain ms':>10} {'Brier':>7}"
    )
    print(head)
    for r in rows:
        print(
            f"{r['n']:>7,} {r['kind']:>6} {r['learn_s']:>8.1f} {r['learn_peak_mb']:>8.0f} {r['file_mb']:>8.2f} {r['update_1000_s']:>11.3f} "
            f"{r['load_check_s']:>12.3f} {r['sample_ms']:>9.1f} {r['explain_ms']:>10.1f} {r['brier']:>7.4f}"
        )
    print(
        "\nsample / explain latency relative to n = 50: "
        + ", ".join(
            f"n={r['n']:,}: {r['sample_ms'] / base['sample_ms']:.2f}x / {r['explain_ms'] / base['explain_ms']:.2f}x" for r in rows[1:]
        )
    )
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
