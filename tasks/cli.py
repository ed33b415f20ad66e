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


MAX_LINE = 1000
"""An error line is cut to this many characters (the readers already cut the values they echo)."""


class UsageError(Exception):
    """Bad input from the user: reported in one line with exit code 2."""


class _Parser(argparse.ArgumentParser):
    """argparse with its errors in one line (the usage is one ``--help`` away), like every other error."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, one_line(f"{self.prog}: error: {message} (see {self.prog} --help)") + "\n")


def one_line(text: str) -> str:
    """``text`` as one line of at most :data:`MAX_LINE` characters: control characters escaped."""
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    return text if len(text) <= MAX_LINE else text[: MAX_LINE - 3] + "..."


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="ttm", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(tasks.commands.__path__), key=lambda m: m.name):
        importlib.import_module(f"tasks.commands.{info.name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    from ttm.errors import InputError
    from ttm.files import clean_up_on_sigterm

    args = build_parser().parse_args(argv)
    warnings.showwarning = lambda message, *_: print(one_line(f"ttm {args.command}: warning: {message}"), file=sys.stderr)
    clean_up_on_sigterm()
    try:
        return int(args.run(args) or 0)
    except (UsageError, InputError) as e:
        print(one_line(f"ttm {args.command}: error: {e}"), file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader went away (`ttm ... | head`): nothing left to say
        sys.stderr.close()
        return 1
    except OSError as e:
        if not e.filename:  # not about a file the user named: an internal error, with its traceback
            raise
        print(one_line(f"ttm {args.command}: error: {e.filename}: {e.strerror or e}"), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ttm {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # python -m tasks.cli: run the imported module, whose UsageError commands raise
    from tasks.cli import main as _main

    sys.exit(_main())
