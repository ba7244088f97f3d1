"""The shipped models through the service: each seed model, run by ``POST /v1/sim/execute`` in its
own world (the request names none) on seeded scenes, against its scenario's R+ in the seed
experiment that made it (its metadata's ``evaluation``).

    python bench/bench_shipped.py [--scenes 20] [--seed-dir service/seed_data]

The app is the real one (FastAPI, SQLite through SQLAlchemy, the simulation worker pool), seeded
from ``--seed-dir`` into a temporary database; requests go through its test client.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from fastapi.testclient import TestClient

from execplain.service.app import create_app
from execplain.service.settings import Settings

SCENARIO_OF = {"drawer_handle": "drawer_handle", "fridge_handle": "fridge_handle", "cup": "pull_cup"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=20)
    parser.add_argument("--seed-dir", default=None, help="default: the packaged seed data (the default world's)")
    args = parser.parse_args()
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        settings = Settings(database_url=f"sqlite:///{Path(tmp) / 'bench.db'}", api_key=None, seed_on_start=True, seed_dir=args.seed_dir)
        with TestClient(create_app(settings)) as client:
            for model in client.get("/v1/models").json()["models"]:
                scenario = SCENARIO_OF[model["object"]]
                meta = model["metadata"]
                ok = severe = 0
                worlds = set()
                for seed in range(args.scenes):
                    r = client.post("/v1/sim/execute", json={"scenario": scenario, "model_id": model["id"], "seed": seed})
                    r.raise_for_status()
                    body = r.json()
                    ok += body["success"]
                    severe += body["severity"] == "severe"
                    worlds.add(body["world"])
                r_plus = meta.get("evaluation", {}).get("r_plus", {})
                row = {
                    "model": model["id"],
                    "scenario": scenario,
                    "model_world": meta.get("world"),
                    "ran_in": sorted(worlds),
                    "successes": f"{ok}/{args.scenes}",
                    "severe": severe,
                    "rate": round(ok / args.scenes, 3),
                    "r_plus_of_its_experiment": f"{r_plus.get('successes')}/{r_plus.get('trials')}",
                    "r_plus_rate": round(r_plus["successes"] / r_plus["trials"], 3) if r_plus.get("trials") else None,
                }
                print(json.dumps(row), "load", " ".join(f"{v:.2f}" for v in os.getloadavg()), flush=True)
    print(f"{time.perf_counter() - started:.0f} s wall")


if __name__ == "__main__":
    main()
