"""Subcommands of the ``execplain`` CLI; each module exposes ``register(subparsers)``."""
