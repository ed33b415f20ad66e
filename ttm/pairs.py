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
        dense = dense.reshape(k, k, per)
        lo, hi = upper_pairs(k)
        both = dense[lo, hi] + dense[hi, lo][:, flip]  # (pairs, per), seen from the lower id
        pair, sub = np.nonzero(both)
        counts.add(pair_key(ids[lo[pair]], ids[hi[pair]]) * per + sub, both[pair, sub])
    elif ascending:
        counts.add(pair_key(a, b) * per + sub, values)
    else:
        up = a < b
        counts.add(pair_key(np.minimum(a, b), np.maximum(a, b)) * per + np.where(up, sub, flip[sub]), values)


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


def chunks(sizes: np.ndarray) -> Iterator[range]:
    """Consecutive demonstrations whose pairs number about 2 million at a time (bounded memory)."""
    pairs_so_far = np.cumsum(sizes * (sizes - 1) // 2)
    if len(sizes) and pairs_so_far[-1] <= 2_000_000:  # all at once (one demonstration, say)
        yield range(len(sizes))
        return
    start = 0
    while start < len(sizes):
        done = pairs_so_far[start - 1] if start else 0
        stop = max(start + 1, int(np.searchsorted(pairs_so_far, done + 2_000_000)))
        yield range(start, min(stop, len(sizes)))
        start = stop


def pairs_of(sizes: np.ndarray, offsets: np.ndarray, demos: range) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs x < y of the items of each demonstration in ``demos`` (items from ``offsets``)."""
    if len(demos) == 1 and offsets[demos[0]] == 0:  # one demonstration's own items (add)
        return upper_pairs(int(sizes[demos[0]]))
    pairs = [upper_pairs(int(sizes[k])) for k in demos]
    if not pairs:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return (np.concatenate([p[0] + offsets[k] for p, k in zip(pairs, demos)]),
            np.concatenate([p[1] + offsets[k] for p, k in zip(pairs, demos)]))


@functools.lru_cache(maxsize=256)
def upper_pairs(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs i < j of ``size`` segments (cached: demonstrations repeat their sizes)."""
    return np.triu_indices(size, k=1)
