"""The samples of the shipped seed models, as bytes: a regression pin (no change at the paper's scale).

``python -m tests.core.seed_samples OUT.json`` writes them; the file in tests/core/data was
written by the code before sparse F and incremental updates existed (commit 232b5da). Its "guided"
entries are the first guided's (``robust_step=0, within_data=False``, still reproducible);
"guided_robust" (today's default guided) was added when the robust ranking came. The pull_cup
entries were rewritten when the shipped pull's F took the duration's offset from the nominal pull
time as its feature (the handles' entries are unchanged; the pull model before that is pinned in
tests/core/test_mixed_features.py). All entries were re-made when the shipped models came to be
learned in the default (panda) world, with one BLAS thread as the tests run (the floating world's
models, kept in service/seed_data/floating, are the earlier ones)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from execplain.reasoning.model import ExecutionModel
from execplain.reasoning.samplers import sampler_for

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "service" / "seed_data" / "models"
EXPERIENCES = ROOT / "service" / "seed_data" / "experiences.jsonl"
METHODS = ("guided", "r_plus", "r_minus")
FIRST_GUIDED = {"robust_step": 0.0, "within_data": False}  # guided before the robust ranking and F's data range


def seed_samples() -> dict[str, Any]:
    """Per shipped model and method: 25 samples (seed 0) in the first seed context of its object, as hex float64."""

    records = [json.loads(line) for line in EXPERIENCES.read_text().splitlines() if line.strip()]
    out: dict[str, Any] = {}
    for path in sorted(MODELS.glob("*.json")):
        model = ExecutionModel.from_json(json.loads(path.read_text()))
        context = next(r["context"] for r in records if r["object"] == model.object_name)
        runs = [(method, method, FIRST_GUIDED if method == "guided" else {}) for method in METHODS] + [("guided_robust", "guided", {})]
        for key, method, options in runs:
            result = model.sample(context, sampler_for(method, **options), count=25, seed=0)
            out[f"{path.stem}/{key}"] = [bytes.hex(json.dumps([s.parameters, s.success_mean, s.success_std]).encode()) for s in result]
    return out


if __name__ == "__main__":
    import scipy.linalg  # noqa: F401  (loaded first, so that the limit below reaches its BLAS)
    from threadpoolctl import threadpool_limits  # as tests/conftest.py: one BLAS thread, the bits the test compares

    threadpool_limits(limits=1)
    Path(sys.argv[1]).write_text(json.dumps(seed_samples(), indent=1, sort_keys=True) + "\n")
