"""JSON input for scenes with the guarantees of ``ttm.files`` (``robot_sim`` must not import ``ttm``).

The same rules, kept in step by the tests that run both (``tests/robot_sim/test_sim_jsonfile.py``): a size
limit, a nesting limit, duplicate keys and integers beyond float range refused; checked numbers that name the
key and show the value cut to :data:`SHOWN` characters (``robot_sim.scene`` checks its keys itself).
"""

from __future__ import annotations

import json
import math
import os
import stat
from typing import Any

MAX_BYTES = 16 * 2**20
"""The largest scene file read (bytes); a scene of a thousand objects is under 200 KB."""
MAX_DEPTH = 32
"""The deepest nesting of arrays and objects accepted; scenes need 4."""
SHOWN = 200
"""Values echoed in messages are cut to this many characters."""
MAX_INT = 2**1023
"""Integers at or beyond this magnitude have no float near them."""


class Invalid(ValueError):
    """One JSON value at fault; the reader adds the file and the item."""


def shown(value: Any) -> str:
    """``repr(value)`` cut to :data:`SHOWN` characters; a big container is not rendered whole."""
    if isinstance(value, (list, dict)) and len(value) > 20:
        value = type(value)(list(value.items())[:20]) if isinstance(value, dict) else value[:20]
    if isinstance(value, int) and value.bit_length() > 1000:  # repr() refuses beyond 4300 digits
        return f"an integer of about {int(abs(value).bit_length() * math.log10(2)) + 1} digits"
    text = repr(value)
    return text if len(text) <= SHOWN else text[: SHOWN - 3] + "..."


def _pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    d = dict(pairs)
    if len(d) != len(pairs):
        keys = [k for k, _ in pairs]
        raise Invalid(f"duplicate key {shown(next(k for i, k in enumerate(keys) if k in keys[:i]))}")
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


def read_json(path: str | os.PathLike, what: str, error: type[Exception]) -> Any:
    """The JSON document in ``path``.

    Raises:
        error: ``"<path>: <reason>"`` for a missing, non-regular, too big, non-UTF-8, malformed or too deep
            file, duplicate keys or integers beyond float range.
    """
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):  # before open(): a FIFO would wait for a writer
            raise error(f"{path}: cannot read {what}: not a regular file")
        with open(path, "rb") as f:
            # f.read(n) allocates n bytes first: ask for what the file holds (and one more, should it grow)
            data = f.read(min(os.fstat(f.fileno()).st_size, MAX_BYTES) + 1)
    except OSError as e:
        raise error(f"{path}: cannot read {what}: {e.strerror or e}") from None
    if len(data) > MAX_BYTES:
        raise error(f"{path}: {what} larger than {MAX_BYTES // 2**20} MiB: refused")
    try:
        doc = json.loads(data.decode("utf-8"), object_pairs_hook=_pairs, parse_int=_int)
    except UnicodeDecodeError as e:
        raise error(f"{path}: cannot read {what}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    except json.JSONDecodeError as e:
        raise error(f"{path}: not JSON: {e.msg} at line {e.lineno} column {e.colno}") from None
    except Invalid as e:
        raise error(f"{path}: {e}") from None
    except RecursionError:
        raise error(f"{path}: nested more than {MAX_DEPTH} levels deep") from None
    if isinstance(doc, (list, dict)) and _too_deep(doc):
        raise error(f"{path}: nested more than {MAX_DEPTH} levels deep")
    return doc


def number(value: Any, key: str, low: float = -math.inf, high: float = math.inf, above: bool = False) -> float:
    """``value`` as a float, checked to be a finite number in ``[low, high]`` (``(low, high]`` with ``above``).

    Raises:
        Invalid: naming ``key``, the range and the value.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise Invalid(f"{key} must be a number, got {shown(value)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise Invalid(f"{key} is not finite ({value})")
    if isinstance(value, int) and abs(value) >= MAX_INT:
        raise Invalid(f"{key} is beyond the range of a number, got {shown(value)}")
    if value < low or value > high or (above and value == low):
        lo = "" if low == -math.inf else f"{'>' if above else '>='} {low:g}"
        hi = "" if high == math.inf else f"<= {high:g}"
        raise Invalid(f"{key} must be a number {' and '.join(filter(None, (lo, hi)))}, got {shown(value)}")
    return float(value)

