"""The ``execplain`` command line. Subcommands live in :mod:`execplain.service.commands` (one module per
area, each with ``register(subparsers)``, listed in ``COMMANDS``); heavy imports happen inside the
commands so start-up stays lean. Every user error exits with status 2 and one line on stderr."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from execplain.rules.errors import ExecplainError

from .commands import core, experiment, explain, ros, scale, serve, transfer
from .commands._args import SHARED_FLAGS, CliError, flag_names, json_argument

__all__ = ["main", "build_parser", "json_argument", "flag_names", "CliError"]


COMMANDS = (core, experiment, explain, ros, scale, serve, transfer)  # each adds its subcommands, in this order


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="execplain", description="Explainable execution models for robot actions (Mitrevski et al., IROS 2020)."
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    for module in COMMANDS:
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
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


def _silence_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush does not fail on the closed pipe."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # no real file descriptor (captured output): nothing to flush
        pass


if __name__ == "__main__":
    sys.exit(main())
