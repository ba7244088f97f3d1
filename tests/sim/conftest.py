"""Fixtures for the simulation tests: one DIRECT client per test session, scenes by seed."""

from __future__ import annotations

import pybullet as p
import pytest

from execplain.sim.world import connect


@pytest.fixture(scope="session")
def client() -> int:
    cid = connect()
    yield cid
    p.disconnect(physicsClientId=cid)
