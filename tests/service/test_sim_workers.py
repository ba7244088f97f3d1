"""A simulation worker that dies does not take the episode route with it: the next episode runs in
a fresh pool (before, every later POST /v1/sim/execute answered 500)."""

from __future__ import annotations

import os
import signal
import time

import pytest

EPISODE = {"scenario": "pull_cup", "parameters": {"duration": 0.4}, "seed": 1, "world": "floating"}


@pytest.mark.slow  # a worker process killed
def test_the_episode_pool_is_replaced_after_its_worker_dies(client):
    first = client.post("/v1/sim/execute", json=EPISODE)
    assert first.status_code == 200, first.text
    pool = client.app.state.services.jobs._pool
    for pid in list(pool._processes):  # the only way to reach a pool's workers
        os.kill(pid, signal.SIGKILL)
    deadline = time.monotonic() + 10
    while not pool._broken and time.monotonic() < deadline:  # the pool notices its dead worker
        time.sleep(0.05)
    assert pool._broken
    again = client.post("/v1/sim/execute", json=EPISODE)
    assert again.status_code == 200, again.text
    assert {k: again.json()["experience"][k] for k in ("success", "parameters", "context")} == {
        k: first.json()["experience"][k] for k in ("success", "parameters", "context")
    }
    assert client.app.state.services.jobs._pool is not pool
