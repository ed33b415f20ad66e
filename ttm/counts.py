"""Exact sparse integer counts: the storage of the temporal task model.

A :class:`SparseCounts` maps int64 keys to int64 totals. Additions are buffered and merged on demand by
one sort, so adding the same items in any order gives the same totals, exactly (integer sums), and the
memory grows with the keys actually added, not with the key space. Weights are counted in fixed point
(:data:`WEIGHT_QUANTUM` per unit, :func:`units`), so that any order of addition gives the same totals.
"""

from __future__ import annotations

import numpy as np

WEIGHT_QUANTUM = 1e-6
"""Counts of weight are integers in units of this weight; a demonstration's weight is rounded to it."""
MAX_TOTAL_WEIGHT = 2**53 * WEIGHT_QUANTUM
"""The largest summed weight of a model (about 9.007e9): supports and ``together`` are summed exactly, in
any order, up to 2**53 units. One demonstration weighs at most :data:`ttm.demonstration.MAX_WEIGHT`."""
MAX_FREQUENCY = 2**62 * WEIGHT_QUANTUM
"""The largest relation frequency (about 4.6e12): a frequency counts every pair of occurrences, so actions
that recur in heavy demonstrations reach it first; int64 holds it exactly."""
_MERGE_AT = 4_000_000
"""Merge the buffer once it holds this many entries (bounds the memory of many small additions)."""


class SparseCounts:
    """int64 totals over sparse int64 keys, exact in any order of addition."""

    def __init__(self) -> None:
        self._keys = np.zeros(0, dtype=np.int64)
        self._values = np.zeros(0, dtype=np.int64)
        self._pending: list[tuple[np.ndarray, np.ndarray]] = []
        self._pending_size = 0

    def add(self, keys: np.ndarray, values: np.ndarray) -> None:
        """Add ``values[k]`` to the total of ``keys[k]`` (keys may repeat)."""
        if len(keys):
            self._pending.append((np.asarray(keys, dtype=np.int64), np.asarray(values, dtype=np.int64)))
            self._pending_size += len(keys)
            if self._pending_size > max(_MERGE_AT, len(self._keys)):
                self._merge()

    def set(self, keys: np.ndarray, values: np.ndarray) -> None:
        """Replace the totals of ``keys`` (unique) by ``values``."""
        self.add(keys, np.asarray(values, dtype=np.int64) - self.get(keys))

    def _merge(self) -> None:
        if not self._pending:
            return
        keys = np.concatenate([self._keys] + [k for k, _ in self._pending])
        values = np.concatenate([self._values] + [v for _, v in self._pending])
        self._pending, self._pending_size = [], 0
        order = np.argsort(keys, kind="stable")
        keys, values = keys[order], values[order]
        starts = np.flatnonzero(np.concatenate([[True], keys[1:] != keys[:-1]])) if len(keys) else np.zeros(0, np.int64)
        self._keys = keys[starts]
        self._values = np.add.reduceat(values, starts) if len(keys) else values

    def items(self) -> tuple[np.ndarray, np.ndarray]:
        """The sorted keys with a total (zero totals included) and their totals (read-only views)."""
        self._merge()
        keys, values = self._keys.view(), self._values.view()
        keys.flags.writeable = values.flags.writeable = False
        return keys, values

    def get(self, keys: np.ndarray) -> np.ndarray:
        """The totals of ``keys`` (0 for a key never added)."""
        self._merge()
        keys = np.asarray(keys, dtype=np.int64)
        if not len(self._keys):
            return np.zeros(keys.shape, dtype=np.int64)
        at = np.minimum(np.searchsorted(self._keys, keys), len(self._keys) - 1)
        return np.where(self._keys[at] == keys, self._values[at], 0)

    def copy(self) -> "SparseCounts":
        other = SparseCounts()
        other._keys, other._values = self.items()[0].copy(), self._values.copy()
        return other

    @property
    def nbytes(self) -> int:
        """The memory the counts hold (keys, totals and buffer)."""
        return self._keys.nbytes + self._values.nbytes + sum(k.nbytes + v.nbytes for k, v in self._pending)


def units(value: float) -> int:
    """A checked weight (finite, within the limits) in fixed-point units."""
    return int(round(value / WEIGHT_QUANTUM))
