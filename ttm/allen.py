"""Soft Allen relations (paper, Section IV-B).

Allen's 13 interval relations are defined over 8 point relations (Tables II and III). The paper softens
"when" with a size-normalised margin ``m_n(x, y) = min(size(x), size(y), m)`` (Table IV, with "when"
meaning ``|difference| <= m_n``) and resolves ambiguity by retrying with the margin reduced by 1 ms until
exactly one relation holds; at margin 0 the crisp relations hold and are mutually exclusive.

:func:`relate_recursive` is that definition, literally. :func:`relate` and :func:`relation_matrix` give the
same answer for every input, vectorised: every pair is evaluated at the full margin at once, and an
ambiguous pair is evaluated again only at the ladder steps where its relation can change.
"""

from __future__ import annotations

import enum
import functools
import itertools
import math
from typing import Sequence

import numpy as np

DEFAULT_MARGIN = 0.33
"""The paper's margin in seconds (330 ms)."""

MARGIN_STEP = 0.001
"""The margin is reduced by 1 ms per retry: the k-th try uses ``margin - k * MARGIN_STEP``."""
MAX_MARGIN = 60.0
"""The largest margin accepted (s). "When" means within a margin of the other endpoint; a minute is far
beyond any human hesitation, and the retry ladder (one step per ms) stays small (60,000 steps)."""


class Relation(enum.Enum):
    """The 13 Allen relations; the first seven are the basic ones, the last six their inverses."""

    BEFORE = "before"
    MEETS = "meets"
    OVERLAPS = "overlaps"
    STARTS = "starts"
    FINISHES = "finishes"
    DURING = "during"
    EQUALS = "equals"
    AFTER = "after"
    MET_BY = "met_by"
    OVERLAPPED_BY = "overlapped_by"
    STARTED_BY = "started_by"
    FINISHED_BY = "finished_by"
    CONTAINS = "contains"

    @property
    def index(self) -> int:
        """Position of the relation in :data:`RELATIONS` (the column of frequency arrays)."""
        return self._position  # set once below: no dict lookup, whose Enum.__hash__ is Python code

    @property
    def inverse(self) -> "Relation":
        """The relation that holds between y and x when this one holds between x and y."""
        return RELATIONS[INVERSE_INDEX[self.index]]

    @property
    def is_basic(self) -> bool:
        """True for the seven basic relations (before ... equals)."""
        return self.index <= 6

    def __str__(self) -> str:
        return self.value


RELATIONS: tuple[Relation, ...] = tuple(Relation)
for _i, _r in enumerate(RELATIONS):
    _r._position = _i
del _i, _r
INVERSE_INDEX = np.array([7, 8, 9, 10, 11, 12, 6, 0, 1, 2, 3, 4, 5])
"""``INVERSE_INDEX[i]`` is the index of the inverse of relation ``i``."""


def parse_relation(name: str) -> Relation:
    """The relation called ``name`` (``"met_by"``, also ``"met by"`` or ``"met-by"``).

    Raises:
        ValueError: naming the unknown relation and the valid ones.
    """
    key = name.strip().lower().replace(" ", "_").replace("-", "_")
    try:
        return Relation(key)
    except ValueError:
        valid = ", ".join(r.value for r in RELATIONS)
        raise ValueError(f"unknown Allen relation {name!r} (valid: {valid})") from None


# --------------------------------------------------------------------------------------------------
# The literal definition
# --------------------------------------------------------------------------------------------------


def _holds(relation: Relation, x: tuple[float, float], y: tuple[float, float], mn: float) -> bool:
    """Table II over the softened point relations of Table IV, inverses by swapping the arguments."""
    if not relation.is_basic:
        return _holds(relation.inverse, y, x, mn)
    xs, xe = x
    ys, ye = y
    starts_before = ys - xs > mn
    starts_when = abs(xs - ys) <= mn
    starts_after = xs - ys > mn
    ends_before_start = ys - xe > mn
    ends_before_end = ye - xe > mn
    ends_when_start = abs(xe - ys) <= mn
    ends_when_end = abs(xe - ye) <= mn
    ends_after_start = xe - ys > mn
    return {
        Relation.BEFORE: ends_before_start,
        Relation.MEETS: ends_when_start,
        Relation.OVERLAPS: starts_before and ends_before_end and ends_after_start,
        Relation.STARTS: starts_when and ends_before_end,
        Relation.FINISHES: starts_after and ends_when_end,
        Relation.DURING: starts_after and ends_before_end,
        Relation.EQUALS: starts_when and ends_when_end,
    }[relation]


def relate_recursive(
    x: tuple[float, float], y: tuple[float, float], margin: float = DEFAULT_MARGIN, _step: int = 0
) -> Relation:
    """The paper's definition, written literally: the specification :func:`relate` must match.

    While more than one relation holds, or none, the margin is reduced by 1 ms and the relations are
    evaluated again; at margin 0 the crisp relations hold.
    """
    m = max(margin - _step * MARGIN_STEP, 0.0)
    mn = min(x[1] - x[0], y[1] - y[0], m)
    holding = [r for r in RELATIONS if _holds(r, x, y, mn)]
    if len(holding) == 1:
        return holding[0]
    if m == 0.0:  # cannot happen for valid intervals: crisp relations are exclusive and exhaustive
        raise ValueError(f"no unique crisp relation between {x} and {y}: {holding}")
    return relate_recursive(x, y, margin, _step + 1)


# --------------------------------------------------------------------------------------------------
# The vectorised equivalent
# --------------------------------------------------------------------------------------------------


def _holding(ss, ee, es, se, mn) -> np.ndarray:
    """Which of the 13 relations hold, as a boolean array with a last axis of 13.

    ``ss = xs - ys``, ``ee = xe - ye``, ``es = xe - ys``, ``se = xs - ye`` (IEEE subtraction is
    antisymmetric, so ``ys - xe == -es`` exactly and this agrees bit for bit with :func:`_holds`).
    """
    s_when = np.abs(ss) <= mn
    e_when = np.abs(ee) <= mn
    s_before = -ss > mn
    s_after = ss > mn
    e_before = -ee > mn
    e_after = ee > mn
    return np.stack(
        [
            -es > mn,  # before
            np.abs(es) <= mn,  # meets
            s_before & e_before & (es > mn),  # overlaps
            s_when & e_before,  # starts
            s_after & e_when,  # finishes
            s_after & e_before,  # during
            s_when & e_when,  # equals
            se > mn,  # after
            np.abs(se) <= mn,  # met_by
            s_after & e_after & (-se > mn),  # overlapped_by
            s_when & e_after,  # started_by
            s_before & e_when,  # finished_by
            s_before & e_after,  # contains
        ],
        axis=-1,
    )


@functools.cache
def _code_table() -> np.ndarray:
    """Relation index for each sign code ``27 s(ss) + 9 s(ee) + 3 s(es) + s(se)`` (-40 to 40, a negative
    code read from the end), or -1 when not exactly one relation holds; s(d) is -1, 0 or +1 for d < -mn,
    |d| <= mn, d > mn (each relation of Table II is a conjunction of these)."""
    signs = np.array(list(itertools.product((-1, 0, 1), repeat=4)), dtype=float) * 2.0
    holding = _holding(signs[:, 0], signs[:, 1], signs[:, 2], signs[:, 3], 1.0)
    table = np.where(holding.sum(axis=1) == 1, np.argmax(holding, axis=1), -1).astype(np.int64)
    return np.roll(table, -40)  # code c at index c: 0..40 from the start, -40..-1 from the end


_SIGN_WEIGHTS = np.array([27, 9, 3, 1], dtype=np.int8)


def _relation_codes(d: np.ndarray, mn) -> np.ndarray:
    """The relation index (or -1) of the differences ``d = (ss, ee, es, se)``, stacked on the first axis,
    under margins ``mn`` (broadcast against ``d[0]``)."""
    signs = (d > mn).view(np.int8) - (d < -mn).view(np.int8)
    code = (_SIGN_WEIGHTS @ signs.reshape(4, -1)).reshape(signs.shape[1:])  # -40..40 fits int8
    return _code_table()[code]


@functools.lru_cache(maxsize=64)
def _margin_ladder(margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Every margin the recursion may try after the first, ``max(margin - k * 1 ms, 0)`` for k = 1.. until
    0 (descending), and its negation (ascending, for searchsorted)."""
    steps = math.ceil(margin / MARGIN_STEP) + 1
    ladder = np.maximum(margin - np.arange(1, steps + 1) * MARGIN_STEP, 0.0)
    rising = -ladder
    ladder.setflags(write=False)
    rising.setflags(write=False)
    return ladder, rising


_APART_AT = 4096
"""Batches at least this large first set aside the pairs that lie apart (most pairs of a demonstration;
in smaller batches the per-call overhead of doing so outweighs what it saves)."""
_BEFORE, _AFTER = Relation.BEFORE.index, Relation.AFTER.index


def relate_arrays(
    xs: np.ndarray, xe: np.ndarray, ys: np.ndarray, ye: np.ndarray, margin: float = DEFAULT_MARGIN
) -> np.ndarray:
    """Relation indices (into :data:`RELATIONS`) between intervals ``x[i]`` and ``y[i]``, elementwise.

    Inputs are validated by the caller (finite, start < end); ``margin`` must be >= 0.
    """
    xs, xe, ys, ye = (np.asarray(a, dtype=float) for a in (xs, xe, ys, ye))
    if xs.ndim == 1 and xs.size >= _APART_AT:
        # x ends more than the margin before y starts (or starts more than it after y ends): then all
        # four differences lie beyond every m_n on one side, so the first try gives before (after) alone.
        near = (xe - ys >= -margin) & (xs - ye <= margin)
        if 2 * np.count_nonzero(near) < xs.size:
            result = np.where(xs < ys, _BEFORE, _AFTER)  # right for the pairs apart
            near = np.flatnonzero(near)
            result[near] = _relate_near(xs[near], xe[near], ys[near], ye[near], margin)
            return result
    return _relate_near(xs, xe, ys, ye, margin)


def _relate_near(xs: np.ndarray, xe: np.ndarray, ys: np.ndarray, ye: np.ndarray, margin: float) -> np.ndarray:
    d = np.empty((4, *xs.shape))
    np.subtract(xs, ys, out=d[0])  # ss
    np.subtract(xe, ye, out=d[1])  # ee
    np.subtract(xe, ys, out=d[2])  # es
    np.subtract(xs, ye, out=d[3])  # se
    size = np.minimum(xe - xs, ye - ys)
    result = _relation_codes(d, np.minimum(size, margin))
    ambiguous = np.flatnonzero(result < 0)
    if ambiguous.size:
        # Along the ladder m_n only decreases, and a difference d changes its sign code exactly at the
        # first step where m_n < |d|. So the codes are constant between those steps: trying the (at most
        # four) steps where one of the pair's differences crosses finds the ladder's first unique code.
        ladder, rising = _margin_ladder(float(margin))
        a = ambiguous
        da = d[:, a]
        steps = np.minimum(np.searchsorted(rising, -np.abs(da.T), side="right"), ladder.size - 1)  # first m < |d|
        mn = np.minimum(size[a, None], ladder[steps])
        codes = _relation_codes(da[:, :, None], mn)
        # the unique code at the earliest of those steps (after the last crossing the crisp code holds;
        # two candidates at one step share their margin, so their code)
        first = np.where(codes >= 0, steps, ladder.size).argmin(axis=1)
        result[a] = codes[np.arange(a.size), first]
    return result


def relation_matrix(starts: Sequence[float], ends: Sequence[float], margin: float = DEFAULT_MARGIN) -> np.ndarray:
    """Relation indices between every ordered pair of n intervals, as an (n, n) integer array.

    ``matrix[i, j]`` is the relation of interval i to interval j; the diagonal is ``equals``.
    """
    s = np.asarray(starts, dtype=float)
    e = np.asarray(ends, dtype=float)
    n = s.size
    i, j = np.triu_indices(n, k=1)
    upper = relate_arrays(s[i], e[i], s[j], e[j], margin)
    matrix = np.full((n, n), Relation.EQUALS.index, dtype=np.int64)
    matrix[i, j] = upper
    matrix[j, i] = INVERSE_INDEX[upper]
    return matrix


def check_interval(interval: Sequence[float], what: str = "interval") -> tuple[float, float]:
    """``interval`` as a ``(start, end)`` float tuple.

    Raises:
        ValueError: when it is not two finite numbers with start < end.
    """
    try:
        start, end = (float(v) for v in interval)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be two numbers (start, end), got {interval!r}") from None
    if not (math.isfinite(start) and math.isfinite(end)):
        raise ValueError(f"{what} has a non-finite time: ({start}, {end})")
    if not end > start:
        raise ValueError(f"{what} must end after it starts: ({start}, {end})")
    return start, end


def relate(x: Sequence[float], y: Sequence[float], margin: float = DEFAULT_MARGIN) -> Relation:
    """The soft Allen relation of interval ``x`` to interval ``y``, both ``(start, end)`` in seconds.

    Identical to :func:`relate_recursive` for every input. ``margin=0`` gives the crisp relations, and
    ``relate(y, x) == relate(x, y).inverse``.

    Raises:
        ValueError: for an invalid interval or a negative margin.
    """
    xs, xe = check_interval(x, "x")
    ys, ye = check_interval(y, "y")
    if not margin >= 0:
        raise ValueError(f"margin must be >= 0, got {margin}")
    return RELATIONS[int(relate_arrays(np.array([xs]), np.array([xe]), np.array([ys]), np.array([ye]), margin)[0])]


# --------------------------------------------------------------------------------------------------
# Composition (for path consistency)
# --------------------------------------------------------------------------------------------------


@functools.cache
def composition_table() -> tuple[tuple[frozenset[Relation], ...], ...]:
    """Allen's transitivity table: ``table[r1][r2]`` holds every r with r1(x, y), r2(y, z) => r(x, z).

    Derived, not transcribed: six endpoints take at most six distinct values, so enumerating all interval
    triples with endpoints in 0..5 meets every qualitative configuration.
    """
    intervals = [(s, e) for s, e in itertools.combinations(range(6), 2)]
    table = [[set() for _ in RELATIONS] for _ in RELATIONS]
    crisp = {(a, b): relate_recursive(a, b, 0.0).index for a in intervals for b in intervals}
    for x, y, z in itertools.product(intervals, repeat=3):
        table[crisp[x, y]][crisp[y, z]].add(RELATIONS[crisp[x, z]])
    return tuple(tuple(frozenset(cell) for cell in row) for row in table)
