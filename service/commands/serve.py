"""``execplain serve`` (the REST service under uvicorn) and ``execplain seed`` (re-create the
shipped seed models and experiences from simulation). FastAPI and uvicorn are imported inside."""

from __future__ import annotations

import argparse
import ipaddress
import json
import logging
import os
import socket
from typing import Any

from ..logs import configure_logging as configure
from ._args import CliError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("serve", help="run the REST service (FastAPI under uvicorn); settings from EXECPLAIN_* variables")
    p.add_argument("--host", default="127.0.0.1", help="interface to bind (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help=f"uvicorn worker processes (default: the cores this process may use, here {available_cores()})",
    )
    p.add_argument("--database-url", default=None, help="overrides EXECPLAIN_DATABASE_URL")
    p.add_argument("--log-level", default=None, help="overrides EXECPLAIN_LOG_LEVEL (debug, info, warning)")
    p.add_argument(
        "--allow-open-writes",
        action="store_true",
        help="serve a host other machines can reach without EXECPLAIN_API_KEY (anyone who reaches it may then write "
        "experiences, models and actions); without this flag such a server refuses to start",
    )
    p.set_defaults(func=cmd_serve)

    p = sub.add_parser("seed", help="re-create the seed models and experiences (service/seed_data) from the simulated experiments")
    p.add_argument("--out", default=None, help="folder to write (default: the packaged service/seed_data)")
    p.add_argument("--seed", type=int, default=0, help="experiment seed (default 0)")
    p.add_argument("--train", type=int, default=50, help="training episodes per scenario (default 50)")
    p.add_argument("--eval", type=int, default=50, help="evaluation episodes per method (default 50)")
    p.add_argument("--workers", type=int, default=1, help="simulation worker processes (default 1)")
    p.set_defaults(func=cmd_seed)


def available_cores() -> int:
    """The CPU cores this process may run on (its affinity mask; os.cpu_count() where there is none)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def configure_logging(level: str) -> None:
    """execplain's loggers to stderr through the buffered writer of :mod:`execplain.service.logs`."""

    configure(level)


def uvicorn_options(host: str, port: int, max_header_bytes: int = 16 * 1024, keep_alive_s: int = 5) -> dict[str, Any]:
    """The uvicorn settings of ``execplain serve`` (bench/bench_service.py serves its echo baseline
    with the same): h11 with a bound on the request head (httptools has none), a short keep-alive,
    and the request head's deadline (service.http_protocol)."""
    from ..http_protocol import GuardedH11Protocol  # deferred: imports uvicorn and h11

    return {
        "host": host,
        "port": port,
        "access_log": False,
        "log_level": "warning",
        "lifespan": "on",
        "http": GuardedH11Protocol,
        "h11_max_incomplete_event_size": max_header_bytes,
        "timeout_keep_alive": keep_alive_s,
    }


def run_uvicorn(factory: str, host: str, port: int, workers: int, **options: Any) -> None:
    """Serve the app made by ``factory`` ("module:function") in ``workers`` processes."""
    import uvicorn  # deferred: keeps `execplain` start-up light

    uvicorn.run(factory, factory=True, workers=workers, **uvicorn_options(host, port, **options))


def cmd_serve(args: argparse.Namespace) -> int:
    if not 0 <= args.port <= 65535:
        raise CliError(f"must be in [0, 65535], got {args.port}", field="--port")
    workers = available_cores() if args.workers is None else args.workers
    if workers < 1:
        raise CliError(f"must be at least 1, got {workers}", field="--workers")
    if args.database_url:
        os.environ["EXECPLAIN_DATABASE_URL"] = args.database_url
    if args.log_level:
        os.environ["EXECPLAIN_LOG_LEVEL"] = args.log_level
    # one BLAS thread per worker process, read by each BLAS library as it loads (the workers are
    # fresh processes): multithreaded BLAS spins on the tiny solves of a request (measured: a
    # triangular solve of F's std took 40% of a sampling worker's CPU with two workers)
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    from pydantic import ValidationError  # deferred: keeps `execplain` start-up light

    from ..settings import Settings  # deferred: keeps `execplain` start-up light

    try:
        settings = Settings()
    except ValidationError as exc:
        err = exc.errors()[0]
        raise CliError(
            str(err.get("msg")).removeprefix("Value error, "), field="EXECPLAIN_" + str(err.get("loc", ("?",))[0]).upper()
        ) from None
    if settings.api_key is None and not is_loopback(args.host) and not args.allow_open_writes:
        raise CliError(
            f"{args.host} can be reached from other machines and EXECPLAIN_API_KEY is not set, so any client there could "
            "write experiences, models and actions: set EXECPLAIN_API_KEY, serve 127.0.0.1, or pass --allow-open-writes "
            "to accept open writes",
            field="--host",
        )
    configure_logging(settings.log_level)
    if settings.api_key is None and not is_loopback(args.host):
        logging.getLogger("execplain.app").warning(
            "open writes on %s (--allow-open-writes): any client that reaches it may write", args.host
        )
    _check_port_free(args.host, args.port)  # before preparing: a server that cannot serve must not touch the database
    # tables, interrupted jobs and seed data once, here: workers (and restarted workers) skip it
    from sqlalchemy.exc import SQLAlchemyError

    from ..app import prepare_database  # deferred: keeps `execplain` start-up light

    try:
        prepare_database(settings)
    except (SQLAlchemyError, ModuleNotFoundError) as exc:  # a bad URL, an unknown driver, a database that refuses us
        raise CliError(
            f"cannot use the database {_redact(settings.database_url)}: {str(exc).splitlines()[0]}", field="EXECPLAIN_DATABASE_URL"
        ) from None
    os.environ["EXECPLAIN_PREPARE_ON_START"] = "false"
    logging.getLogger("execplain.app").info(
        "serving on http://%s:%d with %d worker(s) (database %s)", args.host, args.port, workers, _redact(settings.database_url)
    )
    limits = {"max_header_bytes": settings.max_header_bytes, "keep_alive_s": settings.keep_alive_s}
    if workers > 1:
        run_uvicorn("execplain.service.commands.serve:worker_app", args.host, args.port, workers, **limits)
    else:
        import uvicorn  # deferred: keeps `execplain` start-up light

        from ..app import create_app  # deferred: keeps `execplain` start-up light

        config = uvicorn.Config(
            create_app(settings.model_copy(update={"prepare_on_start": False})), **uvicorn_options(args.host, args.port, **limits)
        )
        configure_logging(settings.log_level)  # again: uvicorn's Config configured logging after ours
        uvicorn.Server(config).run()
    return 0


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine only (127.0.0.0/8, ::1, localhost): nobody else can
    connect. Any other name or address (0.0.0.0 and :: included) counts as reachable."""

    if host.lower() in ("localhost", "localhost."):
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def _check_port_free(host: str, port: int) -> None:
    """Exit 2 naming --port when (host, port) cannot be bound (another server has it)."""

    if port == 0:
        return
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as uvicorn binds: a port in TIME_WAIT is free
        try:
            s.bind((host, port))
        except OSError as exc:
            raise CliError(f"cannot listen on {host}:{port}: {exc.strerror or exc}", field="--port") from None


def worker_app() -> object:
    """The app factory of each uvicorn worker process (``--workers N``)."""
    # deferred: keeps `execplain` start-up light
    from ..app import create_app
    from ..settings import Settings

    settings = Settings()
    configure_logging(settings.log_level)
    return create_app(settings)


def _redact(url: str) -> str:
    """A database URL without its password, for the log."""
    if "@" in url and "://" in url:
        scheme, rest = url.split("://", 1)
        creds, host = rest.rsplit("@", 1)
        return f"{scheme}://{creds.split(':', 1)[0]}:***@{host}"
    return url


def cmd_seed(args: argparse.Namespace) -> int:
    if args.train < 1 or args.eval < 0 or args.workers < 1:
        raise CliError("need --train >= 1, --eval >= 0, --workers >= 1", field="--train")
    import scipy.linalg  # noqa: F401  (deferred, as the app does: loaded first, so that the limit reaches its BLAS)
    from threadpoolctl import threadpool_limits  # deferred: keeps `execplain` start-up light

    from ..store.seed import default_seed_dir, generate_seed_data  # deferred: keeps `execplain` start-up light

    # one BLAS thread, as the app and the tests run: F relearned there from the shipped experiences gives the same bits
    with threadpool_limits(limits=1):
        summary = generate_seed_data(args.out, seed=args.seed, n_train=args.train, n_eval=args.eval, workers=args.workers)
    for scenario, doc in summary.items():
        print(json.dumps({"scenario": scenario, "train": doc["train"], "r_plus": doc["r_plus"]}))
    print(f"seed data written to {args.out or default_seed_dir()}")
    return 0
