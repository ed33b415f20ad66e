"""A decorator that ticks its child only while it admits it, and says itself what the outcome is.

py_trees' :class:`~py_trees.decorators.Decorator` always ticks its child; a :class:`Gate` first asks
:meth:`Gate.admits` (which may also record what the gate saw), ticks the child only when admitted, and then
settles its own status in ``update``: RUNNING while it holds the child back, for example.
:class:`~bt_nodes.synchronise.RelationGate` holds a skill until its fixed relations allow it, and
:class:`~bt_nodes.shared.RunOnce` runs a shared action only in the subtask that runs it.
"""

from __future__ import annotations

import typing

import py_trees
from py_trees.common import Status


class Gate(py_trees.decorators.Decorator):
    """A decorator whose child is ticked only while :meth:`admits` is true."""

    def admits(self) -> bool:
        """Whether to tick the child in this tick (called once per tick, before ``update``)."""
        raise NotImplementedError

    def tick(self) -> typing.Iterator[py_trees.behaviour.Behaviour]:
        """Tick the child when admitted, then settle the status in ``update``.

        Yields:
            the child's behaviours when it is ticked, then this gate.
        """
        if self.status != Status.RUNNING:
            self.initialise()
        if self.admits():
            yield from self.decorated.tick()
        new_status = self.update()
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self
