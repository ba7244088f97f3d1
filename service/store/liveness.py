"""Whether a process that owns a row (a job, a learn lease) still runs: its identity by pid.

Both the job manager and the learn queue record (host, pid, identity) and reclaim the rows of
owners that are gone; a pid alone is reused, its start time is not.
"""

from __future__ import annotations

import os

__all__ = ["process_started"]


def process_started(pid: int) -> str | None:
    """An identity of the live process ``pid``: its start time in clock ticks since boot (Linux),
    or "alive" where /proc is absent; None if no such process runs."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[19]  # field 22: starttime
    except FileNotFoundError:
        if os.path.isdir("/proc/self"):
            return None
    except (OSError, IndexError):
        return None
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except PermissionError:
        pass
    return "alive"
