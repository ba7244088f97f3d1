"""The ``execplain`` command line. Subcommands live in :mod:`execplain.service.commands` (one module per
area, each with ``register(subparsers)``, listed in ``COMMANDS``); heavy imports happen inside the
commands so start-up stays lean. Every user error exits with status 2 and one line on stderr."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from types import ModuleType

from execplain.rules.errors import ExecplainError

from .commands import ros
from .commands._args import SHARED_FLAGS, CliError, flag_names, json_argument

__all__ = ["main", "build_parser", "json_argument", "flag_names", "CliError"]

# What `execplain[full]` adds to the light install (the REST client and the ROS 2 node).
FULL_INSTALL_ONLY = frozenset(
    {
        "clingo",
        "numpy",
        "scipy",
        "sklearn",
        "threadpoolctl",
        "pybullet",
        "pybullet_data",
        "fastapi",
        "fastapi_offline",
        "uvicorn",
        "starlette",
        "sqlalchemy",
        "psycopg",
        "pydantic",
        "pydantic_settings",
        "tqdm",
        "matplotlib",
        "orjson",
        "rdflib",
    }
)
FULL_INSTALL_HINT = "this command needs the full install: pip install 'execplain[full]' (this one has the light client and the ROS 2 node)"


def _needs_full_install(exc: ModuleNotFoundError) -> bool:
    return (exc.name or "").split(".")[0] in FULL_INSTALL_ONLY


try:
    from .commands import core, experiment, explain, scale, serve, transfer

    COMMANDS: tuple[ModuleType, ...] = (core, experiment, explain, ros, scale, serve, transfer)  # each adds its subcommands, in this order
    LIGHT_INSTALL = False
except ModuleNotFoundError as exc:  # the light install: only the ROS 2 node's commands are there
    if not _needs_full_install(exc):
        raise
    COMMANDS, LIGHT_INSTALL = (ros,), True


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="execplain", description="Explainable execution models for robot actions (Mitrevski et al., IROS 2020)."
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    for module in COMMANDS:
        module.register(sub)
    return parser


def _command_names(parser: argparse.ArgumentParser) -> set[str]:
    return {name for action in parser._actions if isinstance(action, argparse._SubParsersAction) for name in action.choices}


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    words = [a for a in (sys.argv[1:] if argv is None else argv) if not a.startswith("-")]
    if LIGHT_INSTALL and words and words[0] not in _command_names(parser):
        print(f"execplain: error: {words[0]}: {FULL_INSTALL_HINT}", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # inside the try: a closed pipe shows here, not at interpreter exit
        return code
    except ExecplainError as exc:
        if exc.field in SHARED_FLAGS:  # core names every command spells the same way
            exc.field = SHARED_FLAGS[exc.field]
        print(f"execplain: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader went away (`execplain explain ... | head`): what was written is the output
        _silence_stdout()
        return 0
    except OSError as exc:
        print(f"execplain: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except ModuleNotFoundError as exc:
        if not _needs_full_install(exc):
            raise
        print(f"execplain: error: {FULL_INSTALL_HINT} (no module {exc.name!r})", file=sys.stderr)
        return 2


def _silence_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush does not fail on the closed pipe."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # no real file descriptor (captured output): nothing to flush
        pass


if __name__ == "__main__":
    sys.exit(main())
