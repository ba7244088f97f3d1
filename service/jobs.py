"""Simulation off the event loop: PyBullet episodes and experiments run in worker processes.

Workers are started by ``forkserver`` (``spawn`` where there is none): forking the server, whose
threads hold locks and clingo Controls, is unsafe. Each worker keeps one PyBullet DIRECT client.
An experiment runs in a process of its own, so that cancelling it stops exactly that process. Its
worker reports its progress (episodes done / total) into a small file per job, which
:meth:`JobManager.progress` reads while the job runs.
"""

from __future__ import annotations

import base64
import json
import logging
import multiprocessing
import os
import socket
import tempfile
import threading
import time
import uuid
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from multiprocessing.connection import wait
from typing import TYPE_CHECKING, Any

from execplain.sim.scenarios import DEFAULT_WORLD
from execplain.sim.world import process_client

from .limits import LimitReached
from .store.liveness import process_started

if TYPE_CHECKING:
    from .store.db import Database
    from .store.idempotency import IdempotentRequest

__all__ = ["JobManager", "run_episode", "run_experiment_job"]

log = logging.getLogger("execplain.jobs")
_POLL_S = 0.2  # how often a job's thread looks for a cancellation while it waits or runs
NOT_SETTINGS = ("scenario", "record")  # the fields of an experiment request that are no ExperimentSettings
JOB_RETRY_AFTER_S = 30  # Retry-After when the job limit is reached (an experiment takes about a minute)


def _init_worker() -> None:
    process_client()


def run_episode(
    scenario: str, seed: int, parameters: dict[str, float] | None, snapshot: bool, world: str = DEFAULT_WORLD
) -> dict[str, Any]:
    """One PyBullet episode on the evaluation scene of (seed, index 0) in ``world``; worker-process entry point."""
    from execplain.sim.protocol import make_trial, run_trial  # deferred: only worker processes load the simulator

    png = None
    with tempfile.TemporaryDirectory(prefix="execplain-snap-") as tmp:
        path = os.path.join(tmp, "snapshot.png") if snapshot else None
        episode = run_trial(make_trial(scenario, seed, "eval", 0, parameters=parameters, snapshot=path, world=world))
        if path is not None and os.path.exists(path):
            with open(path, "rb") as fh:
                png = base64.b64encode(fh.read()).decode("ascii")
    return {"experience": episode.experience, "diagnostics": _jsonable(episode.diagnostics), "snapshot_png_base64": png}


def _progress_path(job_id: str) -> str:
    folder = os.path.join(tempfile.gettempdir(), "execplain-jobs")
    os.makedirs(folder, exist_ok=True)
    return os.path.join(folder, f"{job_id}.progress")


def run_experiment_job(scenario: str, settings: dict[str, Any], job_id: str | None = None) -> dict[str, Any]:
    """The paper's experiment as a request's ``settings`` say (fields of
    :class:`execplain.sim.settings.ExperimentSettings`) in this worker; returns JSON only."""
    # deferred: only worker processes load the simulator
    from execplain.sim.experiment import ExperimentSettings, format_table, run_experiment

    def report(done: int, total: int) -> None:
        if job_id is None:
            return
        path = _progress_path(job_id)
        with open(path + ".tmp", "w") as fh:
            fh.write(f"{done / total:.4f}")
        os.replace(path + ".tmp", path)  # readers never see a half-written file

    result = run_experiment(scenario, ExperimentSettings.from_json(settings), snapshots=False, on_progress=report)
    return {
        "summary": result.to_json(),
        "table": format_table(result),
        "model": result.model_json,
        "experiences": [e.experience for e in result.train],
    }


def _experiment_process(conn: Any, request: dict[str, Any], job_id: str) -> None:
    """The process of one experiment job: ("ok", result) or ("error", why) down ``conn``."""
    try:
        _init_worker()
        settings = {k: v for k, v in request.items() if k not in NOT_SETTINGS}
        result = run_experiment_job(request["scenario"], settings, job_id)
        conn.send(("ok", result))
    except Exception as exc:
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


class _Job:
    """A job this server process runs: its request, what to do with the result, its cancel flag."""

    def __init__(self, job_id: str, request: dict[str, Any], on_done: Any) -> None:
        self.id, self.request, self.on_done = job_id, request, on_done
        self.cancel = threading.Event()
        self.checked = time.monotonic()


def _jsonable(value: Any) -> Any:
    return json.loads(json.dumps(value, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o)))


class JobManager:
    """A lazily started process pool plus job bookkeeping in the ``jobs`` table."""

    def __init__(self, db: "Database", workers: int = 1, max_open: int = 8) -> None:
        self.db = db
        self.workers = workers
        self.max_open = max_open
        self._pool: ProcessPoolExecutor | None = None
        self._lock = threading.Lock()
        self._jobs: dict[str, _Job] = {}
        self._slots = threading.BoundedSemaphore(workers)  # experiments running at once in this process
        methods = multiprocessing.get_all_start_methods()
        self._context: Any = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")

    @property
    def pool(self) -> ProcessPoolExecutor:
        with self._lock:
            if self._pool is None:
                self._pool = ProcessPoolExecutor(self.workers, mp_context=self._context, initializer=_init_worker)
            return self._pool

    def submit_episode(
        self, scenario: str, seed: int, parameters: dict[str, float] | None, snapshot: bool, world: str = DEFAULT_WORLD
    ) -> "Future[dict[str, Any]]":
        """One episode in the pool; a pool broken by a worker that died is replaced first."""
        try:
            return self.pool.submit(run_episode, scenario, seed, parameters, snapshot, world)
        except BrokenProcessPool:
            self.discard_pool()
            return self.pool.submit(run_episode, scenario, seed, parameters, snapshot, world)

    def discard_pool(self) -> None:
        """Drop a broken pool (a worker died: every later submit would fail) so the next episode
        starts a fresh one."""
        with self._lock:
            pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=False, cancel_futures=True)

    def start_experiment(self, request: dict[str, Any], on_done: Any, idem: "IdempotentRequest | None" = None) -> str:
        """Create a job row and queue the experiment; ``on_done(result) -> dict`` stores what the
        job should keep (e.g. the recorded model) and returns the job's result. With ``idem``, the
        answer {"job_id"} is stored with the job row (a retry gets the same job). LimitReached
        (429) when ``max_open`` jobs are queued or running on this database already.

        Each experiment runs in a process of its own (a pool's busy worker cannot be stopped
        without breaking the pool), at most ``workers`` at a time in this server process; the
        others wait queued. ``cancel`` stops one from any server process on the database."""
        # deferred: worker processes import this module and need no database
        from .store import crud
        from .store.idempotency import idempotent_write, save
        from .store.tables import JobOwnerRow

        job_id = uuid.uuid4().hex
        with idempotent_write(self.db, idem) as session:
            open_jobs = crud.count_open_jobs(session)
            if open_jobs >= self.max_open:
                raise LimitReached(
                    f"{open_jobs} jobs are queued or running, the most this server takes (EXECPLAIN_MAX_OPEN_JOBS); "
                    "retry when one has finished, or cancel one (DELETE /v1/jobs/{id})",
                    field="body",
                    status=429,
                    code="too_many",
                    retry_after_s=JOB_RETRY_AFTER_S,
                )
            crud.add_job(session, job_id, "experiment", request)
            session.add(JobOwnerRow(job_id=job_id, host=socket.gethostname(), pid=os.getpid(), started=process_started(os.getpid()) or ""))
            if idem is not None:
                save(session.connection(), idem, 202, {"job_id": job_id})
        job = _Job(job_id, request, on_done)
        with self._lock:
            self._jobs[job_id] = job
        threading.Thread(target=self._run, args=(job,), name=f"execplain-job-{job_id[:8]}", daemon=True).start()
        return job_id

    def _run(self, job: "_Job") -> None:
        """Wait for a slot, run the experiment in its own process, record how it ended."""
        from .store import crud  # deferred: worker processes import this module and need no database

        try:
            while not self._slots.acquire(timeout=_POLL_S):
                if self._cancelled(job):
                    return
            try:
                with self.db.write() as session:  # queued -> running, unless cancelled meanwhile (by any server process)
                    if not crud.start_job(session, job.id):
                        return
                values = self._execute(job)
            finally:
                self._slots.release()
            if values is None:
                return
            with self.db.write() as session:
                crud.finish_job(session, job.id, **values)
        except Exception:  # pragma: no cover - database gone at shutdown
            log.exception("job %s: could not run or record it", job.id)
        finally:
            with self._lock:
                self._jobs.pop(job.id, None)
            try:
                os.remove(_progress_path(job.id))
            except OSError:
                pass

    def _execute(self, job: "_Job") -> dict[str, Any] | None:
        """The job's final values (succeeded or failed), or None when it was cancelled."""

        parent, child = self._context.Pipe(duplex=False)
        proc = self._context.Process(target=_experiment_process, args=(child, job.request, job.id), daemon=True)
        proc.start()
        child.close()
        outcome: tuple[str, Any] | None = None
        try:
            while outcome is None:
                ready = wait([parent, proc.sentinel], timeout=_POLL_S)
                if parent in ready:
                    try:
                        outcome = parent.recv()
                    except EOFError:
                        outcome = ("error", f"the experiment's process ended (exit code {proc.exitcode})")
                elif proc.sentinel in ready:
                    proc.join()
                    outcome = ("error", f"the experiment's process ended (exit code {proc.exitcode})")
                elif self._cancelled(job):
                    return None
        finally:
            if proc.is_alive():
                proc.terminate()
            proc.join(5)
            if proc.is_alive():  # pragma: no cover - ignored SIGTERM
                proc.kill()
                proc.join()
            parent.close()
        if self._cancelled(job):
            return None
        if outcome[0] == "error":
            log.warning("job %s failed: %s", job.id, outcome[1])
            return {"status": "failed", "progress": 1.0, "error": str(outcome[1])[:2000]}
        try:
            return {"status": "succeeded", "progress": 1.0, "result": job.on_done(outcome[1])}
        except Exception as exc:  # the job fails, the server does not
            log.warning("job %s failed: %s", job.id, exc)
            return {"status": "failed", "progress": 1.0, "error": f"{type(exc).__name__}: {exc}"[:2000]}

    def _cancelled(self, job: "_Job") -> bool:
        """Whether the job was cancelled: by this process (at once) or, as its row says, by
        another one (looked up at most every second)."""
        if job.cancel.is_set():
            return True
        now = time.monotonic()
        if now - job.checked < 1.0:
            return False
        job.checked = now
        from .store import crud  # deferred: worker processes import this module and need no database

        with self.db.session() as session:
            row = crud.get_job(session, job.id)
        if row is None or row.status == "cancelled":
            job.cancel.set()
        return job.cancel.is_set()

    def cancel(self, job_id: str) -> bool:
        """Cancel a queued or running job: its row ends ``cancelled`` and its process is stopped
        (by the server process that runs it, within a second when that is another one). False
        when the job had finished already; KeyError when there is no such job."""
        from .store import crud  # deferred: worker processes import this module and need no database

        with self.db.write() as session:
            done = crud.cancel_job(session, job_id)
        if done is None:
            raise KeyError(job_id)
        with self._lock:
            job = self._jobs.get(job_id)
        if job is not None:
            job.cancel.set()
        return done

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
        from sqlalchemy import select, update  # deferred: worker processes import this module and need no database

        from .store.tables import JobOwnerRow, JobRow, utcnow  # deferred: worker processes import this module and need no database

        host = socket.gethostname()
        with self.db.write() as session:
            open_jobs = session.execute(
                select(JobRow.id, JobOwnerRow.host, JobOwnerRow.pid, JobOwnerRow.started)
                .outerjoin(JobOwnerRow, JobOwnerRow.job_id == JobRow.id)
                .where(JobRow.status.in_(("queued", "running")))
            ).all()
            gone = [
                job
                for job, h, pid, started in open_jobs
                if h is None or (h == host and process_started(int(pid)) not in (started, "alive"))
            ]
            elsewhere = sum(1 for _, h, _, _ in open_jobs if h is not None and h != host)
            if elsewhere:
                log.info("%d open job(s) belong to servers on other hosts; left as they are", elsewhere)
            if not gone:
                return 0
            res = session.execute(
                update(JobRow)
                .where(JobRow.id.in_(gone), JobRow.status.in_(("queued", "running")))
                .values(status="failed", error="interrupted: the server running it stopped", updated_at=utcnow())
            )
            return int(res.rowcount or 0)  # type: ignore[attr-defined]

    def shutdown(self) -> None:
        """Stop the workers: running episodes and experiments end with the server (their jobs are
        failed by the next start-up, as their process is gone)."""
        with self._lock:
            pool, self._pool = self._pool, None
            jobs = list(self._jobs.values())
        for job in jobs:  # their threads stop the processes; the rows are failed below
            job.cancel.set()
        if pool is not None:
            processes = list(getattr(pool, "_processes", {}).values())  # no public way to stop busy workers before Python 3.14
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in processes:
                if proc.is_alive():
                    proc.terminate()
        self._fail_own("interrupted: the server running it was stopped")

    def _fail_own(self, error: str) -> None:
        """Fail this process's open jobs (at shutdown: nothing will finish them)."""
        from sqlalchemy import select, update  # deferred: worker processes import this module and need no database

        from .store.tables import JobOwnerRow, JobRow, utcnow  # deferred: worker processes import this module and need no database

        try:
            with self.db.write() as session:
                mine = select(JobOwnerRow.job_id).where(JobOwnerRow.host == socket.gethostname(), JobOwnerRow.pid == os.getpid())
                session.execute(
                    update(JobRow)
                    .where(JobRow.id.in_(mine), JobRow.status.in_(("queued", "running")))
                    .values(status="failed", error=error, updated_at=utcnow())
                )
        except Exception:  # pragma: no cover - the database is gone already
            log.exception("could not mark this server's open jobs as failed")
