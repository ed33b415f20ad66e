"""Action pairs as keys of the model's counts, and the counting of a batch of pairs.

Actions are ids in order of first appearance. The pair of ids ``lo < hi`` has the key
``lo * MAX_ACTIONS + hi``; what is counted per pair (its 13 relations, which of the two came first) is
``key * per + sub``, stated from the lower id: seen from the other action, ``sub`` reads ``flip[sub]``
(a relation's inverse).
"""

from __future__ import annotations

import functools
from typing import Iterator

import numpy as np

from ttm.counts import SparseCounts

MAX_ACTIONS = 1 << 24
"""A model holds at most this many distinct actions (pair keys are int64)."""


def pair_key(lo, hi):
    """The key of the action pair ``lo < hi`` (ids)."""
    return np.asarray(lo, dtype=np.int64) * MAX_ACTIONS + hi


def add_pairs(counts: SparseCounts, a: np.ndarray, b: np.ndarray, sub: np.ndarray | int, per: int, values: np.ndarray,
              flip: np.ndarray, ascending: bool = False) -> None:
    """Add ``values`` to the entries ``(pair(min(a, b), max(a, b)) * per + sub)``, where ``flip[sub]`` is
    ``sub`` seen from the other action of the pair (a relation's inverse).

    A large batch whose actions' pairs fit a dense array no larger than a few times its entries is
    summed there first (exact integer sums either way; far fewer entries to merge). ``ascending`` says
    that ``a < b`` throughout, so a small batch is keyed as it is (``add`` one demonstration at a time).
    """
    if not len(a):
        return
    present = np.zeros(int(max(a.max(), b.max())) + 1, dtype=bool) if len(a) >= 4096 else None
    if present is not None:
        present[a] = present[b] = True
    k = int(present.sum()) if present is not None else 0
    if present is not None and k * k * per <= 4 * len(a):
        ids = np.flatnonzero(present)
        local = np.cumsum(present) - 1  # an id's position among the batch's ids (order kept)
        dense = np.zeros(k * k * per, dtype=np.int64)
        np.add.at(dense, (local[a] * k + local[b]) * per + sub, values)
        add_dense(counts, ids, dense.reshape(k, k, per), flip)
    elif ascending:
        counts.add(pair_key(a, b) * per + sub, values)
    else:
        up = a < b
        counts.add(pair_key(np.minimum(a, b), np.maximum(a, b)) * per + np.where(up, sub, flip[sub]), values)


def add_dense(counts: SparseCounts, ids: np.ndarray, dense: np.ndarray, flip: np.ndarray) -> None:
    """Add the nonzero counts of ``dense[x, y, sub]`` (``sub`` of ``ids[x]`` to ``ids[y]``; ``ids``
    ascending) to the entries of the pairs; the diagonal is not read."""
    lo, hi = upper_pairs(len(ids))
    both = dense[lo, hi] + dense[hi, lo][:, flip]  # (pairs, per), seen from the lower id
    pair, sub = np.nonzero(both)
    counts.add(pair_key(ids[lo[pair]], ids[hi[pair]]) * dense.shape[2] + sub, both[pair, sub])


def local_pairs(pair: np.ndarray, local: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The local indices of the pairs whose both actions ``local`` maps (>= 0), and which pairs those are."""
    lo, hi = local[pair // MAX_ACTIONS], local[pair % MAX_ACTIONS]
    ok = (lo >= 0) & (hi >= 0)
    return lo[ok], hi[ok], ok


def component_labels(n: int, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The connected-component label (its smallest id) of each of ``n`` nodes joined by edges lo-hi."""
    label = np.arange(n)
    while True:
        low = np.minimum(label[lo], label[hi])
        new = label.copy()
        np.minimum.at(new, lo, low)
        np.minimum.at(new, hi, low)
        new = new[new]  # pointer jumping: follow labels to their roots
        if np.array_equal(new, label):
            return label
        label = new


def pair_groups(sizes: np.ndarray, offsets: np.ndarray, limit: int = 2_000_000) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The index pairs x < y of the items of each demonstration (items from ``offsets``), for
    demonstrations of one size at a time and about ``limit`` pairs at a time (bounded memory; at least
    one demonstration): the demonstrations (m,), and x and y (m * pairs of that size, demonstration-major)."""
    if len(sizes) == 1:  # one demonstration (add)
        x, y = upper_pairs(int(sizes[0]))
        if len(x):
            yield np.zeros(1, np.int64), *((x, y) if offsets[0] == 0 else (x + offsets[0], y + offsets[0]))
        return
    for size in np.unique(sizes[sizes > 1]).tolist():
        which = np.flatnonzero(sizes == size)
        x, y = upper_pairs(size)
        step = max(1, limit // len(x))
        for k in range(0, len(which), step):
            at = offsets[which[k:k + step], None]
            yield which[k:k + step], (at + x).ravel(), (at + y).ravel()


@functools.lru_cache(maxsize=256)
def upper_pairs(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs i < j of ``size`` segments (cached, so read-only: demonstrations repeat their sizes)."""
    pairs = np.triu_indices(size, k=1)
    for p in pairs:
        p.flags.writeable = False
    return pairs
