"""Where episodes run: in this process, in a local process pool, or as Ray tasks (the ``ray`` extra).

Every runner has ``map(fn, items, chunksize)`` yielding results in item order and ``shutdown()``;
each worker process runs ``initializer`` once (the simulation opens its PyBullet DIRECT client
there, :func:`execplain.sim.trials.start_episode_runner`), and every episode is seeded by (seed, phase,
index), so the runner never changes a result. Nothing here knows what an episode is.
"""

from __future__ import annotations

import multiprocessing
import sys
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Protocol

from execplain.rules.errors import InputError

__all__ = ["Runner", "RayRunner", "start_pool", "start_runner", "check_executor", "EXECUTORS"]

EXECUTORS = ("local", "ray")


class Runner(Protocol):
    def map(self, fn: Callable[[Any], Any], items: Iterable[Any], chunksize: int = 1) -> Iterator[Any]: ...

    def shutdown(self) -> None: ...


def _run_chunk(fn: Callable[[Any], Any], chunk: list[Any]) -> list[Any]:
    return [fn(item) for item in chunk]


class RayRunner:
    """Ray tasks of ``chunksize`` episodes on a local Ray (started with ``workers`` CPUs unless one
    runs already) or on the cluster at ``address``; Ray is shut down here only if started here."""

    def __init__(self, workers: int = 1, address: str | None = None) -> None:
        try:
            import ray  # imported here: Ray is an optional extra and slow to import
        except ImportError:
            raise InputError('Ray is not installed; pip install -e ".[ray]"', field="executor") from None
        self._ray = ray
        self._owns = not ray.is_initialized()
        if self._owns:
            kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
            if address is None:
                kwargs["num_cpus"] = workers
            ray.init(address=address, **kwargs)
        self._task = ray.remote(num_cpus=1)(_run_chunk)

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any], chunksize: int = 1) -> Iterator[Any]:
        items = list(items)
        refs = [self._task.remote(fn, items[s : s + chunksize]) for s in range(0, len(items), max(1, chunksize))]
        for ref in refs:  # in submission order: the results come back in item order
            yield from self._ray.get(ref)

    def shutdown(self) -> None:
        if self._owns:
            self._ray.shutdown()


def start_pool(workers: int, initializer: Callable[[], Any] | None = None) -> ProcessPoolExecutor:
    """Worker processes, started now (before any thread of ours exists, so forking is safe).

    fork where the platform has it: spawn would re-import the caller's main module, which
    breaks scripts without a ``__main__`` guard."""
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() and sys.platform != "darwin" else "spawn"
    sys.stdout.flush()  # forked children would otherwise flush the parent's buffered output again
    sys.stderr.flush()
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context(method), initializer=initializer)
    pool.submit(int).result()  # launches all workers
    return pool


def check_executor(executor: str, workers: int, address: str | None) -> None:
    """InputError naming the argument unless ``start_runner`` can start this runner."""
    if executor not in EXECUTORS:
        raise InputError(f"executor must be one of {', '.join(EXECUTORS)}, got {executor!r}", field="executor")
    if address is not None and executor != "ray":
        raise InputError("an address needs the ray executor", field="address")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers must be an integer of at least 1, got {workers!r}", field="workers")


def start_runner(
    executor: str = "local", workers: int = 1, address: str | None = None, initializer: Callable[[], Any] | None = None
) -> Runner | None:
    """A runner for ``executor``: None (this process) for local with one worker, a process pool for
    local with several (each running ``initializer`` first), Ray tasks for ``ray``."""
    check_executor(executor, workers, address)
    if executor == "ray":
        return RayRunner(workers, address)
    if workers == 1:
        return None
    return start_pool(workers, initializer)  # type: ignore[return-value]
