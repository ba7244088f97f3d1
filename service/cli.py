"""The ``execplain`` command line. Subcommands live in :mod:`execplain.service.commands` (one module per
area, each with ``register(subparsers)``); heavy imports happen inside the commands so start-up
stays lean. Every user error exits with status 2 and one line on stderr."""

from __future__ import annotations

import argparse
import importlib
import json
import os
import pkgutil
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import execplain.service.commands as commands
from execplain.rules.errors import ExecplainError

__all__ = ["main", "build_parser", "json_argument", "flag_names", "CliError"]


class CliError(ExecplainError):
    """A bad command-line argument."""


def json_argument(text: str, name: str) -> Any:
    """Parse a JSON command-line argument, rejecting NaN/Infinity, with a clear error."""

    def reject(const: str) -> float:
        raise ValueError(f"{const} is not a finite number")

    try:
        return json.loads(text, parse_constant=reject)
    except (json.JSONDecodeError, ValueError) as exc:
        raise CliError(f"invalid JSON: {exc}", field=name) from None


SHARED_FLAGS = {"seed": "--seed"}  # a core error's field -> the flag, for arguments every command names alike


@contextmanager
def flag_names(**flags: str) -> Iterator[None]:
    """Core errors name the argument (``tau``); on the command line the error names its flag (``--tau``)."""
    try:
        yield
    except ExecplainError as exc:
        if exc.field in flags:
            exc.field = flags[exc.field]
        raise


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="execplain", description="Explainable execution models for robot actions (Mitrevski et al., IROS 2020)."
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        try:
            module = importlib.import_module(f"execplain.service.commands.{info.name}")
        except ModuleNotFoundError as exc:
            if not _needs_full_install(exc):
                raise
            parser.set_defaults(light_install=True)  # the light install (client and ROS 2 node) lacks this command
            continue
        if hasattr(module, "register"):
            module.register(sub)
    return parser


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


def _missing_command(parser: argparse.ArgumentParser, argv: Sequence[str]) -> str | None:
    """The command named on the line when this install (the light one) does not have it."""
    known = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    words = [a for a in argv if not a.startswith("-")]
    if parser.get_default("light_install") and words and words[0] not in known:
        return words[0]
    return None


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    missing = _missing_command(parser, sys.argv[1:] if argv is None else argv)
    if missing is not None:
        print(f"execplain: error: {missing}: {FULL_INSTALL_HINT}", file=sys.stderr)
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
