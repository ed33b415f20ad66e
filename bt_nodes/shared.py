"""Actions shared by several subtasks: a hold is held in each of them, any other action runs once.

Step 4 of inference copies only a spanning action (a ``hold bowl`` during several pours) into several
subtasks, but a structure read from a file or written by hand may share any action: one made before that
rule put the banana pour (``lift -> pour -> place cuttingboard``) into four subtasks. A tree from
:func:`~bt_nodes.build_tree` never executes one action occurrence twice:

* a shared action that spans a partner in every subtask that has it (:meth:`ttm.structure.Subtask.spans`)
  is a hold, and each subtask holds it while its partners run;
* any other shared action is one :class:`Occurrence`, run by a :class:`RunOnce` in each of its subtasks:
  the subtask that reaches it first runs it, and another subtask that reaches it meanwhile waits for it
  (RUNNING) and then passes over it (SUCCESS) without running it again.

An occurrence belongs to the subtask that runs it: if that subtask is halted or its skill fails, another
may run it; if that subtask is tried again, its retry runs it again, like every other action of the retry.
"""

from __future__ import annotations

from dataclasses import dataclass

import py_trees
from py_trees.common import Status

from bt_nodes.gate import Gate
from ttm.structure import TaskStructure


@dataclass
class Occurrence:
    """The one run of an action that several subtasks share (not a hold).

    Attributes:
        action: the action name.
        owner: the subtask that runs it or ran it (None before, or after its run failed or was halted).
        done: the owner's run of it succeeded.
    """

    action: str
    owner: str | None = None
    done: bool = False


def occurrences(structure: TaskStructure) -> dict[str, Occurrence]:
    """One :class:`Occurrence` per shared action that is not held in each of its subtasks."""
    return {a: Occurrence(a) for a, subtasks in structure.shared_actions().items()
            if not all(s.spans(a) for s in subtasks)}


class RunOnce(Gate):
    """One subtask's copy of a shared action: runs its skill unless another subtask runs or ran it.

    Args:
        subtask: the name of the subtask this copy belongs to.
        child: the skill behaviour.
        occurrence: the action's occurrence, shared by every copy.
    """

    def __init__(self, subtask: str, child: py_trees.behaviour.Behaviour, occurrence: Occurrence):
        super().__init__(name=f"once {occurrence.action} ({subtask})", child=child)
        self.subtask = subtask
        self.occurrence = occurrence

    def initialise(self) -> None:
        """A new run of the owner (its subtask tried again) runs the occurrence again."""
        if self.occurrence.owner == self.subtask:
            self.occurrence.done = False

    def admits(self) -> bool:
        """Claim the occurrence when nobody holds it; tick the skill only while this copy owns it, unfinished."""
        occurrence = self.occurrence
        if occurrence.owner is None:
            occurrence.owner, occurrence.done = self.subtask, False
        return occurrence.owner == self.subtask and not occurrence.done

    def update(self) -> Status:
        """SUCCESS once the occurrence is done (here or in another subtask); RUNNING while it runs; the
        skill's FAILURE when this copy ran it and failed."""
        occurrence = self.occurrence
        if occurrence.owner != self.subtask:
            if occurrence.done:
                self.feedback_message = f"{occurrence.action}: done in {occurrence.owner}"
                return Status.SUCCESS
            self.feedback_message = f"waiting for {occurrence.owner} to {occurrence.action}"
            return Status.RUNNING
        self.feedback_message = self.decorated.feedback_message
        if self.decorated.status == Status.RUNNING:
            return Status.RUNNING
        if self.decorated.status == Status.SUCCESS:
            occurrence.done = True
            return Status.SUCCESS
        occurrence.owner = None  # failed: another subtask (or this one's retry) may run it
        return Status.FAILURE

    def terminate(self, new_status: Status) -> None:
        """Halted while running the occurrence: give it up, so that another subtask may run it."""
        if new_status == Status.INVALID and self.occurrence.owner == self.subtask and not self.occurrence.done:
            self.occurrence.owner = None
