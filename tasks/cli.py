"""ttm learns temporal task models from bimanual demonstrations, infers their subtasks and constraints, and runs them as behaviour trees on a simulated bimanual robot.

Exit codes: 0 success; 2 bad input (one line on stderr naming the file, no traceback); 1 internal error
or, for commands that say so, a failed run.
"""

from __future__ import annotations

import argparse
import importlib
import pathlib
import pkgutil
import re
import sys
import warnings

import tasks.commands


MAX_LINE = 1000
"""An error line is cut to this many characters (the readers already cut the values they echo)."""


class UsageError(Exception):
    """Bad input from the user: reported in one line with exit code 2."""


def plain(text: str) -> str:
    """Help text without reStructuredText markup: ``code`` and :role:`target` become their text."""
    return re.sub(r":[a-z]+:`~?([^`]*)`", r"\1", re.sub(r"``([^`]*)``", r"\1", text))


class _PlainFormatter(argparse.HelpFormatter):
    """argparse's formatter over :func:`plain` text (the descriptions are the commands' docstrings)."""

    def _format_text(self, text: str) -> str:
        return super()._format_text(plain(text))

    def _expand_help(self, action: argparse.Action) -> str:
        return plain(super()._expand_help(action))


class _Parser(argparse.ArgumentParser):
    """argparse with its errors in one line (the usage is one ``--help`` away), like every other error,
    and plain help text."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _PlainFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, one_line(f"{self.prog}: error: {message} (see {self.prog} --help)") + "\n")


def one_line(text: str) -> str:
    """``text`` as one line of at most :data:`MAX_LINE` characters: control characters escaped."""
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    return text if len(text) <= MAX_LINE else text[: MAX_LINE - 3] + "..."


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="ttm", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"ttm {version()}", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(tasks.commands.__path__), key=lambda m: m.name):
        importlib.import_module(f"tasks.commands.{info.name}").register(sub)
    return parser


def progress(label: str, unit: str):
    """A tqdm progress bar on stderr when stderr is a terminal (a log file gets none), else None; the bar is
    fed ``(done, total)``, and optionally a short ``postfix`` shown after it (``"9 succeeded"``)."""
    if not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    bar = None

    def update(done: int, total: int, postfix: str | None = None) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=total, desc=label, unit=unit, file=sys.stderr, dynamic_ncols=True)
        if postfix is not None:
            bar.set_postfix_str(postfix, refresh=False)
        bar.update(done - bar.n)
        if done >= total:
            bar.close()

    return update


def version() -> str:
    """The installed distribution's version, else the checkout's pyproject.toml."""
    from importlib import metadata

    try:
        return metadata.version("ttm")
    except metadata.PackageNotFoundError:
        pyproject = pathlib.Path(__file__).resolve().parents[1] / "pyproject.toml"
        found = re.search(r'^version\s*=\s*"([^"]+)"', pyproject.read_text(encoding="utf-8"), re.M) if pyproject.is_file() else None
        return found.group(1) if found else "unknown"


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
