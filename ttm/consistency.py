"""Allen path consistency over small qualitative networks (used by inference, step 3).

A network maps ordered node pairs ``(u, v)`` to a bitmask of the relations allowed from u to v (bit i is
``RELATIONS[i]``); a missing pair allows everything. :func:`path_consistent` runs PC-2 (Allen 1983;
Mackworth 1977): it tightens every pair by the composition of the pairs through a third node until
nothing changes, and reports an inconsistency as ``None``. Path consistency is not a complete test for
the full interval algebra, but it rejects every contradiction that shows within three intervals, which
is how a newly fixed relation contradicts relations fixed before it in practice.
"""

from __future__ import annotations

import functools
from typing import Hashable, Iterable

from ttm.allen import INVERSE_INDEX, RELATIONS, Relation, composition_table

ALL = (1 << len(RELATIONS)) - 1
"""The universal relation: every bit set."""


def mask(relations: Iterable[Relation]) -> int:
    """The bitmask of a set of relations."""
    m = 0
    for r in relations:
        m |= 1 << r.index
    return m


def relations(m: int) -> frozenset[Relation]:
    """The relations in bitmask ``m``."""
    return frozenset(r for r in RELATIONS if m >> r.index & 1)


@functools.cache
def _tables() -> tuple[tuple[tuple[int, ...], ...], tuple[int, ...]]:
    """``by_first[r1][B]``: composition of relation r1 with every set B; ``inverse[A]``: inverses of set A."""
    comp = composition_table()
    single = [[mask(comp[r1][r2]) for r2 in range(len(RELATIONS))] for r1 in range(len(RELATIONS))]
    by_first = []
    for r1 in range(len(RELATIONS)):
        row = [0] * (ALL + 1)
        for b in range(1, ALL + 1):
            low = b & -b  # extend the set without its lowest bit by that bit: one table entry each
            row[b] = row[b ^ low] | single[r1][low.bit_length() - 1]
        by_first.append(tuple(row))
    inverse = [0] * (ALL + 1)
    for a in range(1, ALL + 1):
        low = a & -a
        inverse[a] = inverse[a ^ low] | 1 << int(INVERSE_INDEX[low.bit_length() - 1])
    return tuple(by_first), tuple(inverse)


def compose(a: int, b: int) -> int:
    """Every relation x-z possible when x-y is in set ``a`` and y-z in set ``b``."""
    return _compose(_tables()[0], a, b)


def _compose(by_first: tuple[tuple[int, ...], ...], a: int, b: int) -> int:
    if a == ALL or b == ALL:
        return ALL if a and b else 0
    out = 0
    while a:
        low = a & -a
        out |= by_first[low.bit_length() - 1][b]
        a ^= low
    return out


def inverse(a: int) -> int:
    """The set of inverses of the relations in ``a``."""
    return _tables()[1][a]


def path_consistent(
    nodes: Iterable[Hashable],
    network: dict[tuple[Hashable, Hashable], int],
    changed: Iterable[tuple[Hashable, Hashable]] | None = None,
) -> dict | None:
    """The path-consistent tightening of ``network`` over ``nodes``, or None when it is inconsistent.

    Args:
        nodes: the nodes to reason over.
        network: ``(u, v) -> mask`` of the relations allowed from u to v; both directions may be given
            (they are intersected), missing pairs are universal.
        changed: when ``network`` is one this function returned (path consistent, both directions of
            every pair) but for these pairs, only they are intersected and propagated from (incremental
            use); by default every pair is intersected and every constrained pair propagated.

    Returns:
        A new network holding both directions of every constrained pair; the input is not changed.
    """
    by_first, inv = _tables()
    nodes = list(nodes)
    if changed is not None:  # every other pair holds both directions already, intersected
        c, pairs = dict(network), list(changed)
    else:
        c = {}
        for (u, v), m in network.items():
            c[u, v] = c.get((u, v), ALL) & m
            c[v, u] = c.get((v, u), ALL) & inv[m]
        pairs = list(c)
    for (u, v) in pairs:
        both = c.get((u, v), ALL) & inv[c.get((v, u), ALL)]
        if not both:
            return None
        c[u, v], c[v, u] = both, inv[both]
    queue = list(pairs) if changed is not None else [pair for pair in c if c[pair] != ALL]
    while queue:
        i, j = queue.pop()
        cij = c[i, j]
        for k in nodes:
            if k == i or k == j:
                continue
            # a universal pair composes to the universal relation, which tightens nothing: skipped
            cjk = c.get((j, k), ALL)
            if cjk != ALL and not _tighten(c, (i, k), _compose(by_first, cij, cjk), queue, inv):
                return None
            cki = c.get((k, i), ALL)  # (after the first tightening, which may have changed it)
            if cki != ALL and not _tighten(c, (k, j), _compose(by_first, cki, cij), queue, inv):
                return None
    return c


def _tighten(c: dict, pair: tuple, allowed: int, queue: list, inv: tuple[int, ...]) -> bool:
    """Intersect ``c[pair]`` with ``allowed`` (and its inverse); False when nothing is left."""
    old = c.get(pair, ALL)
    new = old & allowed
    if new != old:
        if not new:
            return False
        c[pair] = new
        c[pair[1], pair[0]] = inv[new]
        queue.append(pair)
    return True
