"""The ``ttm`` command.

Exit codes: 0 success; 2 bad input (one line on stderr naming the file, no traceback); 1 internal error
or, for commands that say so, a failed run.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
import warnings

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
    warnings.showwarning = lambda message, *_: print(f"ttm {args.command}: warning: {message}", file=sys.stderr)
    try:
        return int(args.run(args) or 0)
    except (UsageError, InputError) as e:
        print(f"ttm {args.command}: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader went away (`ttm ... | head`): nothing left to say
        sys.stderr.close()
        return 1
    except OSError as e:
        if not e.filename:  # not about a file the user named: an internal error, with its traceback
            raise
        print(f"ttm {args.command}: error: {e.filename}: {e.strerror or e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ttm {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # python -m tasks.cli: run the imported module, whose UsageError commands raise
    from tasks.cli import main as _main

    sys.exit(_main())
