"""Subcommands of ``ttm``: each module defines ``register(subparsers)``; :mod:`tasks.cli` finds them."""
