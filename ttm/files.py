"""Files: JSON input with errors that name the file, and atomic output (replaced whole or not at all)."""

from __future__ import annotations

import json
import os
import pathlib
import tempfile
from typing import Any

from ttm.errors import InputError


def read_json(path: str | os.PathLike, what: str = "file", error: type[InputError] = InputError) -> Any:
    """The JSON document in ``path``.

    Raises:
        error: ``"<path>: <reason>"`` for an unreadable, empty or malformed file.
    """
    try:
        text = pathlib.Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise error(f"{path}: cannot read {what}: not UTF-8 text") from None
    except OSError as e:
        raise error(f"{path}: cannot read {what}: {e.strerror or e}") from None
    if not text.strip():
        raise error(f"{path}: empty file")
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise error(f"{path}: malformed JSON at line {e.lineno}, column {e.colno}: {e.msg}") from None


def write_atomic(path: str | os.PathLike, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder, then rename over it.

    A crash mid-write leaves the old file whole; the temporary file is removed on failure.
    """
    target = pathlib.Path(path)
    try:
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as e:  # name the file the caller asked for, not the temporary one
        raise OSError(e.errno, e.strerror, str(target)) from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode("utf-8") if isinstance(data, str) else data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, _mode(target))  # mkstemp makes 0600; give what a plain open() would
        os.replace(tmp, target)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise


def _mode(target: pathlib.Path) -> int:
    """The mode of the file being replaced, or for a new file the default 0666 less the umask."""
    try:
        return target.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask
