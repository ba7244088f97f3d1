"""Which reasoning calls run on the event loop: only those of a model whose last call of the
same verb took at most ``budget_s`` (a cached model's explanation is a fraction of a
millisecond, and a thread hand-off would cost more than the work). A model never measured, or
measured slow (an expensive spec), runs in the thread pool, so ``/health`` and every other
request keep being answered while it computes."""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable
from typing import Any, TypeVar

from starlette.concurrency import run_in_threadpool

__all__ = ["InlineBudget", "INLINE_BUDGET_S"]

T = TypeVar("T")
INLINE_BUDGET_S = 0.005  # the longest a call may hold the event loop (and so /health) before it moves off


class InlineBudget:
    """Runs ``fn`` inline or in the thread pool by the last measured duration under ``key``."""

    def __init__(self, budget_s: float = INLINE_BUDGET_S, max_keys: int = 4096) -> None:
        self.budget_s, self.max_keys = budget_s, max_keys
        self._seconds: dict[Hashable, float] = {}

    def inline(self, key: Hashable) -> bool:
        return self._seconds.get(key, float("inf")) <= self.budget_s

    async def run(self, key: Hashable, allowed: bool, fn: Callable[..., T], *args: Any) -> T:
        """``fn(*args)``: inline where ``allowed`` (the model is loaded, the request small) and the
        last call under ``key`` was cheap, else in the thread pool; records how long it took."""
        if allowed and self.inline(key):
            return self._timed(key, fn, *args)
        return await run_in_threadpool(self._timed, key, fn, *args)

    def _timed(self, key: Hashable, fn: Callable[..., T], *args: Any) -> T:
        start = time.perf_counter()
        try:
            return fn(*args)
        finally:
            if len(self._seconds) >= self.max_keys and key not in self._seconds:
                self._seconds.clear()  # many models seen: forget, and measure again
            self._seconds[key] = time.perf_counter() - start
