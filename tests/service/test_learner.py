"""Background learning: new versions from the experiences stored since a version."""

from __future__ import annotations

import time

import pytest

from execplain.service.learner import BackgroundLearner, LearnPolicy
from execplain.service.store import crud
from execplain.service.store.db import Database
from execplain.service.store.seed import load_seed_data
from tests.synthetic import grasp_experiences

from .conftest import FLOATING_SEED, make_client, make_settings


@pytest.fixture
def db(tmp_path):
    database = Database(f"sqlite:///{tmp_path / 'l.db'}")
    database.create_all()
    load_seed_data(database, FLOATING_SEED)
    yield database
    database.dispose()


def drawer_versions(db):
    with db.session() as session:
        rows, _ = crud.list_models(session, "grasp_handle", "drawer_handle", 100, 0)
        return [(r.id, r.version, r.n_experiences, r.document["metadata"].get("lineage"), list(r.experience_ids)) for r in rows]


def post(db, records):
    with db.write() as session:
        return crud.add_experiences(session, records)


def test_a_version_is_learned_every_n_new_experiences_and_names_its_parent(db):
    ((parent_id, _, n0, _, parent_ids),) = drawer_versions(db)
    learner = BackgroundLearner(db, LearnPolicy(every_n=20, refit_growth=10.0))
    ids = post(db, grasp_experiences(15, seed=31))
    assert learner.step() == []  # 15 < 20: not yet
    ids += post(db, grasp_experiences(10, seed=32))
    made = learner.step()
    assert len(made) == 1
    versions = drawer_versions(db)
    _, version, n, lineage, exp_ids = versions[-1]
    assert version == 2 and n == n0 + 25
    assert lineage["parent"] == f"model {parent_id}" and lineage["source"]["experience_ids"] == [ids[0], ids[-1]]
    assert exp_ids == parent_ids + ids
    assert versions[0][2] == n0  # the parent version is unchanged
    assert learner.step() == []  # nothing new since version 2


def test_the_time_policy_learns_when_any_experience_waited_long_enough(db):
    now = [time.time()]
    learner = BackgroundLearner(db, LearnPolicy(every_s=60.0, refit_growth=10.0), clock=lambda: now[0])
    post(db, grasp_experiences(3, seed=33))
    assert learner.step() == []
    now[0] += 120.0
    assert len(learner.step()) == 1


def test_a_hyperparameter_refit_is_scheduled_when_the_data_grew_by_the_factor(db):
    learner = BackgroundLearner(db, LearnPolicy(every_n=1, refit_growth=1.5))
    post(db, grasp_experiences(40, seed=34))
    learner.step()
    lineage = drawer_versions(db)[-1][3]
    assert lineage["refit"] == "growth" and lineage["n_at_hyperparameter_fit"] == drawer_versions(db)[-1][2]


def test_the_service_learns_in_the_background(tmp_path):
    settings = make_settings(tmp_path, learn_every_n=5, learn_poll_s=0.1, refit_growth=10.0)
    with make_client(settings) as client:
        assert client.post("/v1/experiences", json={"experiences": grasp_experiences(6, seed=35)}).status_code == 201
        deadline = time.time() + 30
        while time.time() < deadline:
            models = client.get("/v1/models", params={"object": "drawer_handle"}).json()["models"]
            if len(models) > 1:
                break
            time.sleep(0.1)
        assert len(models) == 2 and models[-1]["version"] == 2
