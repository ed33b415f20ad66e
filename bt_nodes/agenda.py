"""Which children of the admissible-subtask selector may start: pending-predecessor counts and the free list.

A choice costs O(1) plus the children held back and the postconditions read: each child keeps the count
of its pending direct predecessors (``_waiting``), updated along its successors when it is done or pending
again, and the *free* children (pending, not running, every direct predecessor done) are kept sorted by
preference (``_free`` holds their ranks). A child done out of order (its postcondition held) makes the
run *irregular*: admissibility then checks every predecessor, not the counts.
"""

from __future__ import annotations

import bisect
import typing

from bt_nodes.constraints import Compiled, Order, preference


class Agenda:
    """The free children of a selector (a mixin of :class:`~bt_nodes.selector.AdmissibleSubtaskSelector`,
    over its :class:`~bt_nodes.records.Records` and its compiled constraints)."""

    order: Order | None
    _compiled: Compiled | None

    def _reset_agenda(self) -> None:
        self._irregular = False  # a child done out of order (a postcondition): count direct predecessors no more
        self._rebuild()

    def _sort_key(self) -> typing.Callable[[str], typing.Any]:
        return preference(self._compiled, self.order)

    def _rebuild(self) -> None:
        """Counts of pending direct predecessors and the sorted free children, from the records (after a compilation)."""
        compiled = self._compiled
        self._waiting: dict[str, int] = {}
        self._free: list[int] = []  # ranks of the pending, not running children whose direct predecessors are done, sorted
        if compiled is None:
            return
        # a child's rank: its place in the preference (or in the child list, with a key function called per choice)
        ranked = list(compiled.names) if callable(self.order) else sorted(compiled.names, key=self._sort_key())
        self._rank = {n: i for i, n in enumerate(ranked)}
        self._ranked = ranked
        done = self._done_set
        if any(not compiled.before[d] <= done for d in done if d in compiled.before):
            self._irregular = True  # new constraints put a done child after a pending one
        for n in compiled.names:
            self._waiting[n] = sum(1 for a in compiled.pred[n] if a not in done)
            if n not in done and not self._waiting[n] and n not in self._started:
                self._free.append(self._rank[n])
        self._free.sort()

    def _preferred(self) -> typing.Iterable[str]:
        """The free children by preference (a key function is called at each choice)."""
        ranked = self._ranked
        if not callable(self.order):
            return (ranked[i] for i in self._free)
        return sorted((ranked[i] for i in self._free), key=self._sort_key())

    def _unfree(self, n: str) -> None:
        i = bisect.bisect_left(self._free, self._rank[n])
        if i < len(self._free) and self._free[i] == self._rank[n]:
            del self._free[i]

    def _refree(self, n: str) -> None:
        """A child that stopped running without being done is free again (if its predecessors still are done)."""
        if self._waiting.get(n, 1) == 0 and n not in self._done_set:
            bisect.insort(self._free, self._rank[n])

    def _mark_done(self, n: str, skipped: bool = False) -> None:
        self._done.append(n)
        self._done_set.add(n)
        if skipped:  # done before its predecessors, maybe: admissibility then checks them all
            self._skipped.add(n)
            self._waits_changed = True
            self._irregular = True
            self._unfree(n)  # (a running child is not on the free list)
        waiting, done, free, rank = self._waiting, self._done_set, self._free, self._rank
        for s in self._compiled.succ[n]:
            waiting[s] -= 1
            if not waiting[s] and s not in done:
                bisect.insort(free, rank[s])
        if self._held:
            self._world_changed()

    def _mark_pending(self, n: str) -> None:
        self._done.remove(n)
        self._done_set.discard(n)
        self._skipped.discard(n)
        self._waits_changed = True
        self._irregular = True
        waiting = self._waiting
        for s in self._compiled.succ[n]:
            if not waiting[s] and s not in self._done_set:
                self._unfree(s)
            waiting[s] += 1
        if not waiting[n]:
            bisect.insort(self._free, self._rank[n])
        self._world_changed()

    def _world_changed(self) -> None:
        """A child became done, or pending again: what waited or failed may work now."""
        if self._held:
            self._held.clear()
            self._waits_changed = True
