"""The samples of the shipped seed models: a regression pin (no change at the paper's scale).

The pin in tests/core/data/seed_samples.json was first written by the code before sparse F and
incremental updates existed (commit 232b5da). Its "guided" entries are the first guided's
(``robust_step=0, within_data=False``, still reproducible); "guided_robust" (today's default
guided) was added when the robust ranking came. The pull_cup entries were rewritten when the
shipped pull's F took the duration's offset from the nominal pull time as its feature (the pull
model before that is pinned in tests/core/test_mixed_features.py). The handles'
"guided_robust" entries were rewritten when guided came to hold every parameter to the range the
robot tried, and every entry when the shipped models came to be learned in the default (panda) world, with one
BLAS thread as the tests run (the floating world's models, kept in service/seed_data/floating, are
the earlier ones). Re-made by
``pytest -m golden --remake-golden tests/core`` (tests/golden_pins.py)."""

from __future__ import annotations

import json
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
    """Per shipped model and method: 25 samples (seed 0) in the first seed context of its object,
    each as [parameters, F's mean, F's std]."""

    records = [json.loads(line) for line in EXPERIENCES.read_text().splitlines() if line.strip()]
    out: dict[str, Any] = {}
    for path in sorted(MODELS.glob("*.json")):
        model = ExecutionModel.from_json(json.loads(path.read_text()))
        context = next(r["context"] for r in records if r["object"] == model.object_name)
        runs = [(method, method, FIRST_GUIDED if method == "guided" else {}) for method in METHODS] + [("guided_robust", "guided", {})]
        for key, method, options in runs:
            result = model.sample(context, sampler_for(method, **options), count=25, seed=0)
            out[f"{path.stem}/{key}"] = [[s.parameters, s.success_mean, s.success_std] for s in result]
    return out
