"""The ``ttm`` command.

Exit codes: 0 success; 2 bad input (one line on stderr naming the file, no traceback); 1 internal error
or, for commands that say so, a failed run.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

import tasks.commands


class UsageError(Exception):
    """Bad input from the user: reported in one line with exit code 2."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ttm", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(tasks.commands.__path__), key=lambda m: m.name):
        importlib.import_module(f"tasks.commands.{info.name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from ttm.errors import InputError

    args = build_parser().parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except (UsageError, InputError) as e:
        print(f"ttm {args.command}: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # e.g. an output folder that does not exist
        print(f"ttm {args.command}: error: {e.filename or ''}: {e.strerror or e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ttm {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
