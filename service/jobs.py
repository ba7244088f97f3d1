"""Simulation off the event loop: PyBullet episodes and experiments run in worker processes.

Workers are started by ``forkserver`` (``spawn`` where there is none): forking the server, whose
threads hold locks and clingo Controls, is unsafe. Each worker keeps one PyBullet DIRECT client.
An experiment's worker reports its progress (episodes done / total) into a small file per job,
which :meth:`JobManager.progress` reads while the job runs.
"""
from __future__ import annotations

import base64
import logging
import multiprocessing
import os
import socket
import tempfile
import threading
import uuid
from concurrent.futures import Future, ProcessPoolExecutor
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .store.db import Database
    from .store.idempotency import IdempotentRequest

__all__ = ["JobManager", "run_episode", "run_experiment_job"]

log = logging.getLogger("execplain.jobs")


def _init_worker() -> None:
    from sim.world import process_client

    process_client()


def run_episode(scenario: str, seed: int, parameters: dict[str, float] | None, snapshot: bool) -> dict[str, Any]:
    """One PyBullet episode on the evaluation scene of (seed, index 0); worker-process entry point."""
    from sim.protocol import make_trial, run_trial

    png = None
    with tempfile.TemporaryDirectory(prefix="execplain-snap-") as tmp:
        path = os.path.join(tmp, "snapshot.png") if snapshot else None
        episode = run_trial(make_trial(scenario, seed, "eval", 0, parameters=parameters, snapshot=path))
        if path is not None and os.path.exists(path):
            with open(path, "rb") as fh:
                png = base64.b64encode(fh.read()).decode("ascii")
    return {"experience": episode.experience, "diagnostics": _jsonable(episode.diagnostics), "snapshot_png_base64": png}


def _progress_path(job_id: str) -> str:
    folder = os.path.join(tempfile.gettempdir(), "execplain-jobs")
    os.makedirs(folder, exist_ok=True)
    return os.path.join(folder, f"{job_id}.progress")


def run_experiment_job(scenario: str, n_train: int, n_eval: int, seed: int, job_id: str | None = None,
                       acquisition: str = "random") -> dict[str, Any]:
    """The paper's experiment (Algorithm 1 + evaluation, training by ``acquisition``) in this worker; returns JSON only."""
    from sim.experiment import format_table, run_experiment

    def report(done: int, total: int) -> None:
        if job_id is None:
            return
        path = _progress_path(job_id)
        with open(path + ".tmp", "w") as fh:
            fh.write(f"{done / total:.4f}")
        os.replace(path + ".tmp", path)  # readers never see a half-written file

    result = run_experiment(scenario, n_train=n_train, n_eval=n_eval, seed=seed, workers=1, out=None, progress=False, snapshots=False,
                            on_progress=report, acquisition=acquisition)
    return {"summary": result.to_json(), "table": format_table(result), "model": result.model_json,
            "experiences": [e.experience for e in result.train]}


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


def _jsonable(value: Any) -> Any:
    import json

    return json.loads(json.dumps(value, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o)))


class JobManager:
    """A lazily started process pool plus job bookkeeping in the ``jobs`` table."""

    def __init__(self, db: "Database", workers: int = 1) -> None:
        self.db = db
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None
        self._lock = threading.Lock()

    @property
    def pool(self) -> ProcessPoolExecutor:
        with self._lock:
            if self._pool is None:
                methods = multiprocessing.get_all_start_methods()
                ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
                self._pool = ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=_init_worker)
            return self._pool

    def submit_episode(self, scenario: str, seed: int, parameters: dict[str, float] | None, snapshot: bool) -> "Future[dict[str, Any]]":
        return self.pool.submit(run_episode, scenario, seed, parameters, snapshot)

    def start_experiment(self, request: dict[str, Any], on_done: Any, idem: "IdempotentRequest | None" = None) -> str:
        """Create a job row, run the experiment in a worker; ``on_done(result) -> dict`` stores
        what the job should keep (e.g. the recorded model) and returns the job's result. With
        ``idem``, the answer {"job_id"} is stored with the job row (a retry gets the same job)."""
        from .store import crud
        from .store.idempotency import idempotent_write, save

        from .store.tables import JobOwnerRow

        job_id = uuid.uuid4().hex
        with idempotent_write(self.db, idem) as session:
            crud.add_job(session, job_id, "experiment", request)
            session.add(JobOwnerRow(job_id=job_id, host=socket.gethostname(), pid=os.getpid(), started=process_started(os.getpid()) or ""))
            if idem is not None:
                save(session.connection(), idem, 202, {"job_id": job_id})
        future = self.pool.submit(run_experiment_job, request["scenario"], request["n_train"], request["n_eval"], request["seed"], job_id,
                                  request.get("acquisition", "random"))
        with self.db.write() as session:
            crud.update_job(session, job_id, status="running", progress=0.0)

        def finished(fut: "Future[dict[str, Any]]") -> None:
            try:
                result = on_done(fut.result())
                values: dict[str, Any] = {"status": "succeeded", "progress": 1.0, "result": result}
            except Exception as exc:  # the job fails, the server does not
                log.warning("job %s failed: %s", job_id, exc)
                values = {"status": "failed", "progress": 1.0, "error": f"{type(exc).__name__}: {exc}"[:2000]}
            try:
                with self.db.write() as session:
                    crud.update_job(session, job_id, **values)
            except Exception:  # pragma: no cover - database gone at shutdown
                log.exception("job %s: could not record the result", job_id)
            try:
                os.remove(_progress_path(job_id))
            except OSError:
                pass

        future.add_done_callback(finished)
        return job_id

    @staticmethod
    def progress(job_id: str) -> float | None:
        """The running experiment's progress (0 to 1) as its worker last reported it, if any."""
        try:
            with open(_progress_path(job_id)) as fh:
                return min(1.0, max(0.0, float(fh.read())))
        except (OSError, ValueError):
            return None

    def fail_interrupted(self) -> int:
        """Mark jobs left queued or running by a process that is gone as failed (on start-up).

        A job whose process still runs (another server on the same database) is left alone, and
        so is one owned by another host, which this server cannot see (it says how many)."""
        from sqlalchemy import select, update

        from .store.tables import JobOwnerRow, JobRow, utcnow

        host = socket.gethostname()
        with self.db.write() as session:
            open_jobs = session.execute(select(JobRow.id, JobOwnerRow.host, JobOwnerRow.pid, JobOwnerRow.started)
                                        .outerjoin(JobOwnerRow, JobOwnerRow.job_id == JobRow.id)
                                        .where(JobRow.status.in_(("queued", "running")))).all()
            gone = [job for job, h, pid, started in open_jobs
                    if h is None or (h == host and process_started(int(pid)) not in (started, "alive"))]
            elsewhere = sum(1 for _, h, _, _ in open_jobs if h is not None and h != host)
            if elsewhere:
                log.info("%d open job(s) belong to servers on other hosts; left as they are", elsewhere)
            if not gone:
                return 0
            res = session.execute(update(JobRow).where(JobRow.id.in_(gone), JobRow.status.in_(("queued", "running")))
                                  .values(status="failed", error="interrupted: the server running it stopped", updated_at=utcnow()))
            return int(res.rowcount or 0)  # type: ignore[attr-defined]

    def shutdown(self) -> None:
        """Stop the workers: running episodes and experiments end with the server (their jobs are
        failed by the next start-up, as their process is gone)."""
        with self._lock:
            pool, self._pool = self._pool, None
        if pool is not None:
            processes = list(getattr(pool, "_processes", {}).values())  # no public way to stop busy workers before Python 3.14
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in processes:
                if proc.is_alive():
                    proc.terminate()
            self._fail_own("interrupted: the server running it was stopped")

    def _fail_own(self, error: str) -> None:
        """Fail this process's open jobs (at shutdown: nothing will finish them)."""
        from sqlalchemy import select, update

        from .store.tables import JobOwnerRow, JobRow, utcnow

        try:
            with self.db.write() as session:
                mine = select(JobOwnerRow.job_id).where(JobOwnerRow.host == socket.gethostname(), JobOwnerRow.pid == os.getpid())
                session.execute(update(JobRow).where(JobRow.id.in_(mine), JobRow.status.in_(("queued", "running")))
                                .values(status="failed", error=error, updated_at=utcnow()))
        except Exception:  # pragma: no cover - the database is gone already
            log.exception("could not mark this server's open jobs as failed")
