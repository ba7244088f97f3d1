"""Where episodes run: in this process, in a local process pool, or as Ray tasks (the ``ray`` extra).

Every runner has ``map(fn, items, chunksize)`` yielding results in item order and ``shutdown()``;
each worker process opens its own PyBullet DIRECT client on first use (sim.world.process_client),
and every episode is seeded by (seed, phase, index), so the runner never changes a result.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import Any, Protocol

__all__ = ["Runner", "RayRunner", "start_runner", "EXECUTORS"]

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
            import ray
        except ImportError:
            from rules.errors import InputError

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
        refs = [self._task.remote(fn, items[s:s + chunksize]) for s in range(0, len(items), max(1, chunksize))]
        for ref in refs:  # in submission order: the results come back in item order
            yield from self._ray.get(ref)

    def shutdown(self) -> None:
        if self._owns:
            self._ray.shutdown()


def start_runner(executor: str = "local", workers: int = 1, address: str | None = None) -> Runner | None:
    """A runner for ``executor``: None (this process) for local with one worker, a process pool for
    local with several, Ray tasks for ``ray``."""
    if executor == "ray":
        return RayRunner(workers, address)
    if executor != "local":
        from rules.errors import InputError

        raise InputError(f"executor must be one of {', '.join(EXECUTORS)}, got {executor!r}", field="executor")
    if address is not None:
        from rules.errors import InputError

        raise InputError("an address needs --executor ray", field="address")
    if workers <= 1:
        return None
    from sim.experiment import _start_pool

    return _start_pool(workers)  # type: ignore[return-value]
