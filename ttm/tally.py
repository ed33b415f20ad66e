"""Counting a batch of demonstrations into the model's sparse counts.

A batch's segments come as flat arrays (``ids``, ``starts``, ``ends``, demonstration ``d`` by ``sizes``).
When the actions of the batch are few enough that an array over their pairs is no larger than the work
of the batch itself, the counts are summed in that array first (as the dense model did, but only over
the actions of this batch) and added to the sparse counts once; otherwise every pair is keyed as it is.
Either way the sums are exact integers, so the model does not depend on the path taken.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ttm.allen import INVERSE_INDEX, RELATIONS, relate_arrays
from ttm.counts import SparseCounts
from ttm.pairs import MAX_ACTIONS, add_dense, add_pairs, pair_key, pair_groups, upper_pairs

_N = len(RELATIONS)
_DENSE_MAX = 8_000_000
"""The largest array (entries) summed over a batch's action pairs."""
_DENSE_MIN = 4096
"""Fewer pairs than this are keyed as they are (one demonstration at a time, say)."""
_SAME, _OTHER_FIRST = np.array([0]), np.array([1, 0])
"""``flip`` of :func:`~ttm.pairs.add_pairs` for together (symmetric) and first_before (which of the pair came first)."""


@dataclass(frozen=True)
class Shown:
    """Each action a demonstration of the batch shows, sorted by demonstration and then by action id.

    Attributes:
        demo: the demonstration (its index in the batch).
        action: the action's id.
        count: how often the demonstration shows it.
        first: its first start.
    """

    demo: np.ndarray
    action: np.ndarray
    count: np.ndarray
    first: np.ndarray

    @classmethod
    def of(cls, demo_of: np.ndarray, ids: np.ndarray, starts: np.ndarray) -> "Shown":
        order = np.lexsort((starts, ids, demo_of))  # the first start of an action leads its run
        d, i = demo_of[order], ids[order]
        head = np.flatnonzero(np.concatenate([[True], (d[1:] != d[:-1]) | (i[1:] != i[:-1])])) if len(d) else order
        return cls(d[head], i[head], np.diff(np.append(head, len(d))), starts[order[head]])

    def peak_growth(self, units: np.ndarray) -> int:
        """The most any relation frequency can grow by (units): per demonstration its weight times the
        product of the two largest occurrence counts of different actions (an exact integer)."""
        if len(units) == 1:  # one demonstration (add)
            top = sorted(self.count.tolist())[-2:]
            return top[0] * top[1] * int(units[0]) if len(top) == 2 else 0
        order = np.lexsort((self.count, self.demo))  # by demonstration, then count
        d, c = self.demo[order], self.count[order]
        last = np.flatnonzero(np.append(d[1:] != d[:-1], True)) if len(d) else np.zeros(0, np.int64)
        two = last[(last > 0) & (d[last - 1] == d[last])]
        return sum(a * b * u for a, b, u in zip(c[two].tolist(), c[two - 1].tolist(), units[d[two]].tolist()))


def count_relations(freq: SparseCounts, ids, starts, ends, units, sizes, margin: float) -> None:
    """Add the relation of every pair of segments of different actions within each demonstration
    (weighted by its demonstration) to ``freq``."""
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    pairs = int(sizes @ (sizes - 1)) // 2
    dense = None
    if pairs >= _DENSE_MIN:
        actions, local = _local(ids)
        k = len(actions)
        if k * k * _N <= min(4 * pairs, _DENSE_MAX):
            dense = np.zeros(k * k * _N, dtype=np.int64)
    for which, i, j in pair_groups(sizes, offsets):
        w = np.repeat(units[which], len(i) // len(which))
        if dense is not None:
            # Pairs of occurrences of one action fall on the diagonal, which add_dense never reads.
            rel = relate_arrays(starts[i], ends[i], starts[j], ends[j], margin)
            np.add.at(dense, (local[i] * k + local[j]) * _N + rel, w)
        else:
            a, b = ids[i], ids[j]
            keep = a != b
            if not keep.all():
                i, j, a, b, w = i[keep], j[keep], a[keep], b[keep], w[keep]
            add_pairs(freq, a, b, relate_arrays(starts[i], ends[i], starts[j], ends[j], margin), _N, w, INVERSE_INDEX)
    if dense is not None:
        add_dense(freq, actions, dense.reshape(k, k, _N), INVERSE_INDEX)


def count_shown(together: SparseCounts, first: SparseCounts, shown: Shown, units: np.ndarray) -> None:
    """Add, per pair of actions a demonstration shows, its weight to ``together`` and, when one of the
    two starts first (a tie counts for neither), one to ``first`` (key ``pair * 2 + (0: lower id, 1: higher)``)."""
    d, i, t = shown.demo, shown.action, shown.first
    n_demos = len(units)
    per_demo = np.bincount(d, minlength=n_demos)
    pairs = int(per_demo @ (per_demo - 1)) // 2
    if pairs >= _DENSE_MIN:
        actions, local = _local(i)
        k = len(actions)
        # Dense sums cost demonstrations x actions² cheap steps, and their conversion about actions²
        # costly ones, against one costly step per pair shown.
        if k * k <= min(pairs, _DENSE_MAX // 2) and n_demos * k * k <= 32 * pairs:
            _count_shown_dense(together, first, d, local, t, actions, units)
            return
    for which, x, y in pair_groups(per_demo, np.concatenate([[0], np.cumsum(per_demo)])):
        lo, hi = i[x], i[y]  # ids ascend within a demonstration: lo < hi
        add_pairs(together, lo, hi, 0, 1, np.repeat(units[which], len(x) // len(which)), _SAME, ascending=True)
        tx, ty = t[x], t[y]
        ordered = tx != ty
        add_pairs(first, lo[ordered], hi[ordered], (ty < tx)[ordered], 2,
                  np.ones(int(ordered.sum()), dtype=np.int64), _OTHER_FIRST, ascending=True)


def _local(ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct ``ids`` (ascending) and each id's position among them."""
    present = np.zeros(int(ids.max()) + 1 if len(ids) else 0, dtype=bool)
    present[ids] = True
    return np.flatnonzero(present), (np.cumsum(present) - 1)[ids]


def _count_shown_dense(together, first, d, local, t, actions, units) -> None:
    k, n_demos = len(actions), len(units)
    shown_together, before = np.zeros((k, k)), np.zeros((k, k), dtype=np.int64)
    step = max(1, 4_000_000 // (k * k))
    bounds = np.searchsorted(d, np.arange(0, n_demos + step, step))
    for c, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
        rows, weights = d[a:b] - c * step, units[c * step:(c + 1) * step, None]
        presence, starts = np.zeros((len(weights), k)), np.full((len(weights), k), np.inf)
        presence[rows, local[a:b]] = 1.0
        starts[rows, local[a:b]] = t[a:b]
        # Float sums of integers stay exact below 2**53, which bounds the model's total weight.
        shown_together += (presence * weights).T @ presence
        before += ((starts[:, :, None] < starts[:, None, :]) & np.isfinite(starts)[:, None, :]).sum(axis=0)
    lo, hi = upper_pairs(k)
    weight = np.rint(shown_together[lo, hi]).astype(np.int64)
    keep = np.flatnonzero(weight)
    together.add(pair_key(actions[lo[keep]], actions[hi[keep]]), weight[keep])
    add_dense(first, actions, np.stack([before, np.zeros_like(before)], axis=2), _OTHER_FIRST)
