"""Files: the one reading layer for JSON input, and atomic output (replaced whole or not at all).

Reading (every reader of demonstrations, bimacs takes, models, task specs, ground truth and tick logs
goes through it; ``robot_sim.jsonfile`` is its copy for scenes, since ``robot_sim`` must not import
``ttm``):

- :func:`read_json` / :func:`parse_json`: a size limit (:data:`MAX_BYTES`), a nesting limit
  (:data:`MAX_DEPTH`), duplicate keys and integers beyond float range are refused, naming the file
  and where (``NaN`` and ``Infinity`` are read, and refused by :func:`number` with the item they are in);
- :func:`fields`, :func:`number`, :func:`name`, :func:`array`: one checked JSON field each; they raise
  :class:`Invalid` with the reason, and the reader prefixes the file and the item (:func:`at` does it);
- :func:`shown`: a value as it appears in a message, cut to :data:`SHOWN` characters.

Writing: :func:`write_atomic` (see :func:`check_output` for the rules on output paths).
"""

from __future__ import annotations

import errno
import json
import math
import os
import pathlib
import re
import signal
import stat
import sys
import tempfile
import threading
from contextlib import contextmanager
from typing import Any, Iterable, Iterator

from ttm.errors import InputError

MAX_BYTES = 256 * 2**20
"""The largest JSON input read (bytes): far above any real demonstration set, model or tick log, and
small enough to parse in memory."""
MAX_DEPTH = 32
"""The deepest nesting of arrays and objects accepted; the project's formats need at most 6."""
SHOWN = 200
"""Values echoed in messages are cut to this many characters."""
MAX_INT = 2**1023
"""Integers at or beyond this magnitude have no float near them; JSON readers refuse them."""

_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]")


class Invalid(ValueError):
    """One JSON value at fault; the message says what and shows the value. Readers catch it and name the
    file and the item."""


def shown(value: Any) -> str:
    """``repr(value)`` cut to :data:`SHOWN` characters (``...`` marks the cut)."""
    if isinstance(value, int) and value.bit_length() > 1000:  # repr() refuses beyond 4300 digits
        return f"an integer of about {int(abs(value).bit_length() * math.log10(2)) + 1} digits"
    text = repr(value) if not isinstance(value, (list, dict)) or _small(value) else _short_repr(value)
    return text if len(text) <= SHOWN else text[: SHOWN - 3] + "..."


def _small(value: Any) -> bool:
    return len(value) <= 20 and all(not isinstance(v, (list, dict)) for v in (value.values() if isinstance(value, dict) else value))


def _short_repr(value: Any) -> str:
    """A repr of a big or nested container that never builds the whole text (it may be megabytes)."""
    if isinstance(value, dict):
        items = [f"{k!r}: {_short_repr(v) if isinstance(v, (list, dict)) else repr(v)[:SHOWN]}" for k, v in list(value.items())[:5]]
        return "{" + ", ".join(items) + (", ...}" if len(value) > 5 else "}")
    items = [_short_repr(v) if isinstance(v, (list, dict)) else repr(v)[:SHOWN] for v in value[:5]]
    return "[" + ", ".join(items) + (", ...]" if len(value) > 5 else "]")


# --------------------------------------------------------------------------------------------------
# Parsing
# --------------------------------------------------------------------------------------------------


def _pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    d = dict(pairs)
    if len(d) != len(pairs):
        seen: set[str] = set()
        key = next(k for k, _ in pairs if k in seen or seen.add(k))  # type: ignore[func-returns-value]
        raise Invalid(f"duplicate key {shown(key)}")
    return d


def _int(text: str) -> int:
    digits = len(text.lstrip("-"))
    # More than 308 digits is beyond 2**1023 for sure, and is not even converted (Python refuses to convert
    # more than 4300 digits); 308 digits may be either side.
    if digits > 308 or (digits == 308 and abs(int(text)) >= MAX_INT):
        raise Invalid(f"the integer {shown(text)} is beyond the range of a number ({digits} digits)")
    return int(text)


def _too_deep(doc: Any) -> bool:
    """Whether arrays and objects nest deeper than :data:`MAX_DEPTH` (level by level, no recursion)."""
    level = [doc]
    for _ in range(MAX_DEPTH):
        level = [v for c in level for v in (c.values() if type(c) is dict else c) if type(v) is dict or type(v) is list]
        if not level:
            return False
    return True


def parse_json(text: str, source: str, error: type[InputError] = InputError) -> Any:
    """The JSON document in ``text`` (from ``source``, which names it in messages).

    Raises:
        error: ``"<source>: <reason>"`` for malformed JSON, nesting deeper than :data:`MAX_DEPTH`,
            duplicate keys or integers beyond float range.
    """
    if not text.strip():
        raise error(f"{source}: empty file")
    try:
        doc = json.loads(text, object_pairs_hook=_pairs, parse_int=_int)
    except json.JSONDecodeError as e:
        raise error(f"{source}: malformed JSON at line {e.lineno}, column {e.colno}: {e.msg}") from None
    except Invalid as e:
        raise error(f"{source}: {e}") from None
    except RecursionError:  # json's scanner recurses per level: far deeper than MAX_DEPTH
        raise error(f"{source}: nested more than {MAX_DEPTH} levels deep") from None
    if isinstance(doc, (list, dict)) and _too_deep(doc):
        raise error(f"{source}: nested more than {MAX_DEPTH} levels deep")
    return doc


def read_bytes(path: str | os.PathLike, what: str = "file", error: type[InputError] = InputError,
               limit: int | None = None) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them (default :data:`MAX_BYTES`).

    Raises:
        error: ``"<path>: <reason>"`` for a missing, unreadable or too big file, or not a regular file.
    """
    limit = MAX_BYTES if limit is None else limit
    try:
        mode = os.stat(path).st_mode  # before open(): opening a FIFO would wait for a writer
        if not stat.S_ISREG(mode):
            raise error(f"{path}: cannot read {what}: {'is a folder' if stat.S_ISDIR(mode) else 'not a regular file'}")
        with open(path, "rb") as f:
            # f.read(n) allocates n bytes first: ask for what the file holds (and one more, should it grow)
            data = f.read(min(os.fstat(f.fileno()).st_size, limit) + 1)
    except OSError as e:
        raise error(f"{path}: cannot read {what}: {e.strerror or e}") from None
    if len(data) > limit:
        raise too_big(path, what, error, limit)
    return data


def too_big(path: str | os.PathLike, what: str, error: type[InputError] = InputError, limit: int | None = None) -> InputError:
    """The error for a file larger than ``limit`` bytes (default :data:`MAX_BYTES`)."""
    return error(f"{path}: {what} larger than {(MAX_BYTES if limit is None else limit) // 2**20} MiB: refused")


def decode(data: bytes, path: str | os.PathLike, what: str = "file", error: type[InputError] = InputError) -> str:
    """``data`` (read from ``path``) as UTF-8 text.

    Raises:
        error: ``"<path>: cannot read <what>: not UTF-8 text (byte N)"``.
    """
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{path}: cannot read {what}: not UTF-8 text (byte {e.start})") from None


def read_text(path: str | os.PathLike, what: str = "file", error: type[InputError] = InputError) -> str:
    """The UTF-8 text of ``path``, at most :data:`MAX_BYTES` bytes.

    Raises:
        error: ``"<path>: <reason>"`` for a missing, unreadable, too big or non-UTF-8 file.
    """
    return decode(read_bytes(path, what, error), path, what, error)


def read_json(path: str | os.PathLike, what: str = "file", error: type[InputError] = InputError) -> Any:
    """The JSON document in ``path``, read with :func:`read_text` and :func:`parse_json`.

    Raises:
        error: ``"<path>: <reason>"`` for an unreadable, empty, too big, too deep or malformed file.
    """
    return parse_json(read_text(path, what, error), str(path), error)


# --------------------------------------------------------------------------------------------------
# Fields: each raises Invalid(reason); the reader adds the file and the item
# --------------------------------------------------------------------------------------------------


@contextmanager
def at(where: str, error: type[InputError] = InputError) -> Iterator[None]:
    """Turn an :class:`Invalid` raised inside into ``error("<where>: <reason>")``."""
    try:
        yield
    except Invalid as e:
        raise error(f"{where}: {e}") from None


def fields(d: Any, required: Iterable[str] = (), optional: Iterable[str] = (), what: str = "an object") -> dict[str, Any]:
    """``d``, checked to be a JSON object with every ``required`` key and no key outside both lists.

    Raises:
        Invalid: for another type, a missing key, or an unknown key (named, with the known ones).
    """
    required = tuple(required)
    known = (*required, *optional)
    if not isinstance(d, dict):
        raise Invalid(f"expected {what}, got {shown(d)}")
    for key in required:
        if key not in d:
            raise Invalid(f"missing key {key!r}")
    unknown = [k for k in d if k not in known]
    if unknown:
        raise Invalid(f"unknown key {shown(unknown[0])} (known: {', '.join(known)})")
    return d


def number(value: Any, key: str, low: float = -math.inf, high: float = math.inf, *,
           integer: bool = False, above: bool = False) -> Any:
    """``value``, checked to be a finite number (an int with ``integer``) in ``[low, high]``
    (``(low, high]`` with ``above``). ``key`` names it in the message (``"'weight'"``, ``"a frame"``).

    Raises:
        Invalid: naming ``key``, the range and the value.
    """
    kind = "an integer" if integer else "a number"
    if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)):
        raise Invalid(f"{key} must be {kind}, got {shown(value)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise Invalid(f"{key} is not finite ({value})")
    if isinstance(value, int) and abs(value) >= MAX_INT:
        raise Invalid(f"{key} is beyond the range of a number, got {shown(value)}")
    if value < low or value > high or (above and value == low):
        lo = "" if low == -math.inf else f"{'>' if above else '>='} {low:g}"
        hi = "" if high == math.inf else f"<= {high:g}"
        raise Invalid(f"{key} must be {kind} {' and '.join(filter(None, (lo, hi)))}, got {shown(value)}")
    return value


def name(value: Any, key: str, spaces: bool = False) -> str:
    """``value`` stripped, checked to be a non-empty string without control characters (and without
    spaces unless ``spaces``).

    Raises:
        Invalid: naming ``key`` and the value.
    """
    if not isinstance(value, str) or not value.strip():
        raise Invalid(f"{key} must be a non-empty name, got {shown(value)}")
    if _CONTROL.search(value):
        raise Invalid(f"{key} contains a control character: {shown(value)}")
    if not spaces and " " in value.strip():
        raise Invalid(f"{key} must be a name without spaces, got {shown(value)}")
    return value.strip()


def array(value: Any, key: str, length: int | Iterable[int] | None = None, nonempty: bool = False) -> list:
    """``value``, checked to be a JSON array (of ``length`` items, one of them when several).

    Raises:
        Invalid: naming ``key`` and the value.
    """
    lengths = (length,) if isinstance(length, int) else tuple(length) if length is not None else ()
    if not isinstance(value, list) or (lengths and len(value) not in lengths) or (nonempty and not value):
        size = f" of {' or '.join(map(str, lengths))} items" if lengths else " (non-empty)" if nonempty else ""
        raise Invalid(f"{key} must be an array{size}, got {shown(value)}")
    return value


# --------------------------------------------------------------------------------------------------
# Output paths and atomic writes
# --------------------------------------------------------------------------------------------------

STDOUT = "-"
"""The output name that means standard output, for the commands that accept it."""


class OutputError(InputError):
    """An output path that must not be written: a device, FIFO, folder, an input, or not writable."""


def check_output(path: str | os.PathLike, flag: str = "-o", inputs: Iterable[str | os.PathLike] = (),
                 stdout: bool = False) -> None:
    """Refuse, before any work, an output that :func:`write_atomic` must not or cannot write.

    An output is written onto a regular file (a symlink is followed to one) or a new name in an existing,
    writable folder. It must not be one of ``inputs``, nor a ``.json`` file inside an input folder, where
    the next run would read it back as input.

    Raises:
        OutputError: ``"<flag> <path>: <reason>"``.
    """
    if os.fspath(path) == STDOUT:
        if not stdout:
            raise OutputError(f"{flag} -: this output cannot go to standard output; name a file")
        return
    where = f"{flag} {path}"
    target = pathlib.Path(os.path.realpath(path))
    try:
        mode = target.stat().st_mode
    except FileNotFoundError:
        mode = None
    except OSError as e:
        raise OutputError(f"{where}: {e.strerror or e}") from None
    if mode is not None and not stat.S_ISREG(mode):
        kind = "a folder" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode) else "a device" \
            if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode) else "not a regular file"
        raise OutputError(f"{where}: is {kind}; name a regular file to write")
    for inp in inputs:
        source = pathlib.Path(os.path.realpath(inp))
        if source == target:
            raise OutputError(f"{where}: is also an input; write the output to another file")
        if source.is_dir() and target.suffix.lower() == ".json" and source in target.parents:
            raise OutputError(f"{where}: is inside the input folder {inp}, where it would be read as input; "
                              "write it elsewhere")
    if not target.parent.is_dir():
        raise OutputError(f"{where}: the folder {target.parent} does not exist")
    try:  # the real test (permissions, read-only mounts, root): make and remove a temporary file
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
        os.close(fd)
        os.unlink(tmp)
    except OSError as e:
        raise OutputError(f"{where}: cannot write in {target.parent}: {e.strerror or e}") from None


def write_output(path: str | os.PathLike, data: str | bytes | Iterable[str]) -> None:
    """:func:`write_atomic`, or standard output for ``-``."""
    if os.fspath(path) == STDOUT:
        out = sys.stdout
        if isinstance(data, bytes):
            out.flush()
            out.buffer.write(data)
        else:
            for chunk in (data,) if isinstance(data, str) else data:
                out.write(chunk)
        out.flush()
    else:
        write_atomic(path, data)


def write_atomic(path: str | os.PathLike, data: str | bytes | Iterable[str]) -> None:
    """Write ``data`` (text, bytes, or text in chunks, which are encoded and written one at a time) to
    ``path`` through a temporary file in the same folder, then rename over it.

    A symlink is followed: its target is replaced, the link stays. Only a regular file or a new name is
    written; anything else (device, FIFO, folder) is refused untouched. A crash mid-write leaves the old
    file whole; the temporary file is removed on failure, on Ctrl-C and (under the ``ttm`` command) on
    SIGTERM.

    Raises:
        OSError: naming ``path`` (not the temporary file), for a refused target or a failed write
            (a full disk, a read-only folder).
    """
    target = pathlib.Path(os.path.realpath(path))
    try:
        mode = target.stat().st_mode
    except FileNotFoundError:
        mode = None
    if mode is not None and not stat.S_ISREG(mode):
        raise OSError(errno.EISDIR if stat.S_ISDIR(mode) else errno.EINVAL, "not a regular file; refused", os.fspath(path))
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            for chunk in (data,) if isinstance(data, (str, bytes)) else data:
                f.write(chunk.encode("utf-8") if isinstance(chunk, str) else chunk)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, _mode(target))  # mkstemp makes 0600; give what a plain open() would
        os.replace(tmp, target)
        tmp = None
    except OSError as e:  # name the file the caller asked for, not the temporary one
        raise OSError(e.errno, e.strerror, os.fspath(path)) from None
    finally:
        if tmp is not None:
            pathlib.Path(tmp).unlink(missing_ok=True)


def _mode(target: pathlib.Path) -> int:
    """The mode of the file being replaced, or for a new file the default 0666 less the umask."""
    try:
        return target.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def clean_up_on_sigterm() -> None:
    """Turn SIGTERM into :class:`SystemExit` (exit 143) in the main thread, so that ``finally`` blocks run
    and temporary files are removed, as on Ctrl-C."""
    def handler(signum: int, frame: Any) -> None:
        raise SystemExit(128 + signum)

    if threading.current_thread() is threading.main_thread():  # signals are handled there only
        signal.signal(signal.SIGTERM, handler)
