"""Physics clients: one headless DIRECT client per process, rebuilt from scratch per episode.

Rebuilding with `resetSimulation` (rather than saveState/restoreState) keeps episodes identical
across processes and orders; the time step and solver iterations are pinned because the
force-based severe label depends on them.
"""

from __future__ import annotations

import os

from execplain.sim.gripper import DT

__all__ = ["connect", "process_client", "reset_world", "SOLVER_ITERATIONS"]

SOLVER_ITERATIONS = 30

_CLIENT: dict[int, int] = {}  # pid -> client of this process


def connect() -> int:
    """Open a new headless DIRECT client (never the global one) and return its id."""
    import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

    return int(p.connect(p.DIRECT))


def process_client() -> int:
    """This process's client, connected on first use (a client does not survive a fork)."""
    import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

    pid = os.getpid()
    client = _CLIENT.get(pid)
    if client is None or not p.isConnected(physicsClientId=client):
        client = connect()
        _CLIENT[pid] = client
    return client


def reset_world(client: int, gravity: bool = True) -> None:
    """Empty the world and pin the simulation parameters."""
    import pybullet as p  # deferred: the server and the CLI load this module without the physics engine

    p.resetSimulation(physicsClientId=client)
    p.setPhysicsEngineParameter(
        fixedTimeStep=DT,
        numSolverIterations=SOLVER_ITERATIONS,
        numSubSteps=0,
        deterministicOverlappingPairs=1,
        physicsClientId=client,
    )
    p.setGravity(0.0, 0.0, -9.81 if gravity else 0.0, physicsClientId=client)
