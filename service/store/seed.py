"""Seed data: models and experiences of the simulated experiments, shipped in ``service/seed_data``.

``execplain seed`` regenerates them (:func:`generate_seed_data`); the app loads them into an
empty database on first start (:func:`load_seed_data`), a matter of milliseconds.
"""

from __future__ import annotations

import json
import logging
from importlib import resources
from pathlib import Path
from typing import Any

from sqlalchemy.exc import IntegrityError

from execplain.sim.scenarios import DEFAULT_WORLD, PAPER_SCENARIOS

from . import crud
from .db import Database
from .tables import ExperienceRow, ModelRow

__all__ = ["default_seed_dir", "load_seed_data", "generate_seed_data", "SEED_SCENARIOS", "FLOATING_WORLD"]

log = logging.getLogger("execplain.seed")
SEED_SCENARIOS = PAPER_SCENARIOS  # the shipped models: one per paper scenario
FLOATING_WORLD = "floating"  # the paper's setting: its seed data are kept beside the default world's
SEED_JOB_ID = "seed"


def default_seed_dir() -> Path:
    return Path(str(resources.files("execplain.service") / "seed_data"))


def load_seed_data(db: Database, seed_dir: str | Path | None = None) -> tuple[int, int]:
    """Insert the seed experiences and models if the database has neither; (experiences, models) added."""
    folder = Path(seed_dir) if seed_dir else default_seed_dir()
    exp_file, model_dir = folder / "experiences.jsonl", folder / "models"
    if not exp_file.is_file() and not model_dir.is_dir():
        log.info("no seed data in %s; starting empty", folder)
        return 0, 0
    with db.session() as session:
        if crud.count_rows(session, ExperienceRow) or crud.count_rows(session, ModelRow):
            return 0, 0
    records = []
    if exp_file.is_file():
        records = [json.loads(line) for line in exp_file.read_text(encoding="utf-8").splitlines() if line.strip()]
    docs = [json.loads(p.read_text(encoding="utf-8")) for p in sorted(model_dir.glob("*.json"))] if model_dir.is_dir() else []
    try:
        with db.write() as session:
            if crud.count_rows(session, ExperienceRow) or crud.count_rows(session, ModelRow):
                return 0, 0
            # a sentinel row: of several workers starting on one empty database, one seeds
            crud.add_job(session, SEED_JOB_ID, "seed", {"folder": str(folder)})
            crud.update_job(
                session, SEED_JOB_ID, status="succeeded", progress=1.0, result={"experiences": len(records), "models": len(docs)}
            )
            _insert(session, records, docs)
    except IntegrityError:
        return 0, 0  # another process seeded first
    log.info("loaded seed data from %s: %d experiences, %d models", folder, len(records), len(docs))
    return len(records), len(docs)


def _insert(session: Any, records: list[dict[str, Any]], docs: list[dict[str, Any]]) -> None:
    """The experiences, then each model as version 1 linked to the experiences of its (action, object)."""
    ids = crud.add_experiences(session, records)
    by_key: dict[tuple[str, Any], list[int]] = {}
    for eid, rec in zip(ids, records):
        by_key.setdefault((rec["action"], rec.get("object")), []).append(eid)
    for doc in docs:
        key = (doc["action"], doc.get("object"))
        session.add(
            ModelRow(
                action=doc["action"],
                object=doc.get("object"),
                object_key=doc.get("object") or "",
                version=1,
                n_experiences=int(doc["n_experiences"]),
                entropy_threshold=float(doc["entropy_threshold"]),
                document=doc,
                experience_ids=by_key.get(key, []),
            )
        )


def generate_seed_data(
    out_dir: str | Path | None = None, seed: int = 0, n_train: int = 50, n_eval: int = 50, workers: int = 1
) -> dict[str, Any]:
    """Run the experiment of every scenario and write experiences.jsonl and models/<scenario>.json.

    The shipped data come from the default world (what a user's first episode runs in); the
    floating world's (the paper's setting) are written beside them, in ``floating/`` (load them
    with ``EXECPLAIN_SEED_DIR=.../seed_data/floating``). Every model records its world and
    its source in its metadata."""
    root = Path(out_dir) if out_dir else default_seed_dir()
    summary: dict[str, Any] = {}
    for world in dict.fromkeys((DEFAULT_WORLD, FLOATING_WORLD)):
        folder = root if world == DEFAULT_WORLD else root / world
        for scenario, doc in _generate_world(folder, world, seed, n_train, n_eval, workers).items():
            summary[scenario if world == DEFAULT_WORLD else f"{world}/{scenario}"] = doc
    return summary


def _generate_world(folder: Path, world: str, seed: int, n_train: int, n_eval: int, workers: int) -> dict[str, Any]:
    from execplain.sim.experiment import METHODS, ExperimentSettings, run_experiment  # deferred: the server starts without the simulator

    (folder / "models").mkdir(parents=True, exist_ok=True)
    settings = ExperimentSettings(n_train=n_train, n_eval=n_eval, seed=seed, workers=workers, world=world)
    lines, summary = [], {}
    for scenario in SEED_SCENARIOS:
        result = run_experiment(scenario, settings, snapshots=False)
        model = dict(result.model_json)
        model["metadata"] = {
            **model.get("metadata", {}),
            "source": "execplain seed",
            "world": world,
            "scenario": scenario,
            "seed": seed,
            "evaluation": {k: result.counts[k] for k in METHODS},
        }
        (folder / "models" / f"{scenario}.json").write_text(json.dumps(model, sort_keys=True) + "\n", encoding="utf-8")
        lines += [json.dumps(ep.experience, sort_keys=True) for ep in result.train]
        summary[scenario] = result.to_json()
    (folder / "experiences.jsonl").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return summary
