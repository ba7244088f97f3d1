"""Fixtures for the simulation tests: one DIRECT client per test session, scenes by seed."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def client() -> int:
    import pybullet as p

    from sim.world import connect

    cid = connect()
    yield cid
    p.disconnect(physicsClientId=cid)
