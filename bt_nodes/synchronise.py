"""Fixed intra-subtask relations honoured at run time between the threads of a bimanual subtask.

A bimanual subtask runs its threads in a :class:`SubtaskParallel`; every action bound by a fixed
relation to an action of another thread is wrapped in a :class:`RelationGate`, which holds its start
and its end until the relation allows them. The relation ``x r y`` (Allen, basic form) becomes:

============ ==========================================================================
relation     run-time rule
============ ==========================================================================
before/meets y starts after x ended
overlaps     y starts after x started; y ends after x ended
starts       x and y start together; y ends after x ended
finishes     x starts after y started; x and y end together
during       x starts after y started; y ends after x ended (the outer one waits)
equals       x and y start together and end together
============ ==========================================================================

Events are stamped with the subtask's tick count ("pass"). "After" means in a later pass, "together"
means in the same pass: each side waits until both sides are ready in an earlier pass, then both go,
whichever thread the Parallel ticks first. Relations between actions of one thread are the thread's
order and need no gate.
"""

from __future__ import annotations

import enum
import typing
from dataclasses import dataclass

import py_trees
from py_trees.common import Status

from bt_nodes.gate import Gate
from ttm.allen import Relation
from ttm.structure import FixedRelation


class Rule(enum.Enum):
    """What a gated action waits for, relative to its partner."""

    START_WITH = "start together with"
    START_AFTER_START = "start after the start of"
    START_AFTER_END = "start after the end of"
    END_WITH = "end together with"
    END_AFTER_END = "end after the end of"

    @property
    def at_start(self) -> bool:
        """True for the rules that hold the start (the others hold the end)."""
        return self in (Rule.START_WITH, Rule.START_AFTER_START, Rule.START_AFTER_END)


@dataclass(frozen=True)
class Condition:
    """``action`` must ``rule`` ``partner``."""

    action: str
    rule: Rule
    partner: str


def conditions(relation: FixedRelation) -> list[Condition]:
    """The run-time conditions of one fixed relation (see the module table)."""
    basic = relation.basic()
    x, r, y = basic.source, basic.relation, basic.target
    start_with = [Condition(x, Rule.START_WITH, y), Condition(y, Rule.START_WITH, x)]
    end_with = [Condition(x, Rule.END_WITH, y), Condition(y, Rule.END_WITH, x)]
    return {
        Relation.BEFORE: [Condition(y, Rule.START_AFTER_END, x)],
        Relation.MEETS: [Condition(y, Rule.START_AFTER_END, x)],
        Relation.OVERLAPS: [Condition(y, Rule.START_AFTER_START, x), Condition(y, Rule.END_AFTER_END, x)],
        Relation.STARTS: [*start_with, Condition(y, Rule.END_AFTER_END, x)],
        Relation.FINISHES: [Condition(x, Rule.START_AFTER_START, y), *end_with],
        Relation.DURING: [Condition(x, Rule.START_AFTER_START, y), Condition(y, Rule.END_AFTER_END, x)],
        Relation.EQUALS: [*start_with, *end_with],
    }[r]


class Synchroniser:
    """The shared clock and event stamps of one run of a subtask.

    Attributes:
        passes: ticks of the subtask in this run (the first tick is pass 1).
        ready: action -> pass its thread reached it.
        started: action -> pass it started.
        ended: action -> pass it ended (its skill succeeded).
    """

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget every stamp: the subtask starts again."""
        self.passes = 0
        self.ready: dict[str, int] = {}
        self.started: dict[str, int] = {}
        self.ended: dict[str, int] = {}

    def unmet(self, condition: Condition) -> str | None:
        """Why ``condition`` blocks its action in this pass, or None when it holds."""
        a, b, now = condition.action, condition.partner, self.passes
        done = {
            Rule.START_WITH: self.ready.get(a, now) < now and self.ready.get(b, now) < now,
            Rule.START_AFTER_START: self.started.get(b, now) < now,
            Rule.START_AFTER_END: self.ended.get(b, now) < now,
            Rule.END_WITH: self.ended.get(a, now) < now and self.ended.get(b, now) < now,
            Rule.END_AFTER_END: self.ended.get(b, now) < now,
        }[condition.rule]
        return None if done else f"waiting to {condition.rule.value} {b}"


class RelationGate(Gate):
    """Holds a skill's start and end until its fixed relations to other threads allow them.

    While held the gate is RUNNING without ticking the skill (holding an end means the skill has
    succeeded and the gate keeps the arm where it is until the partner is done).

    Args:
        action: the action name (the key of the synchroniser's stamps).
        child: the skill behaviour.
        synchroniser: shared by every gate of the subtask.
        rules: the conditions with ``action`` on the left.
    """

    def __init__(self, action: str, child: py_trees.behaviour.Behaviour, synchroniser: Synchroniser, rules: typing.Sequence[Condition]):
        super().__init__(name=f"sync {action}", child=child)
        self.action = action
        self.synchroniser = synchroniser
        self.rules = tuple(rules)

    def _blocked(self, at_start: bool) -> str | None:
        for rule in self.rules:
            if rule.rule.at_start == at_start:
                why = self.synchroniser.unmet(rule)
                if why:
                    return why
        return None

    def admits(self) -> bool:
        """Stamp the action ready, and started once its start is allowed; tick the skill only between its
        start and its end."""
        sync, a = self.synchroniser, self.action
        if a not in sync.started:
            sync.ready.setdefault(a, sync.passes)
            if self._blocked(at_start=True) is None:
                sync.started[a] = sync.passes
        return a in sync.started and a not in sync.ended

    def update(self) -> Status:
        """RUNNING while the start or the end is held or the skill runs; the skill's FAILURE otherwise."""
        sync, a = self.synchroniser, self.action
        if a not in sync.started:
            self.feedback_message = self._blocked(at_start=True) or ""
            return Status.RUNNING
        if a not in sync.ended:
            self.feedback_message = ""  # the skill says what happens and why it failed
            if self.decorated.status == Status.RUNNING:
                return Status.RUNNING
            if self.decorated.status != Status.SUCCESS:
                self.feedback_message = self.decorated.feedback_message  # the skill's reason, passed up
                return Status.FAILURE
            sync.ended[a] = sync.passes
        why = self._blocked(at_start=False)
        self.feedback_message = why or ""
        return Status.RUNNING if why else Status.SUCCESS


class SubtaskParallel(py_trees.composites.Parallel):
    """The threads of a bimanual (or multimanual) subtask, run together; SUCCESS when all are done.

    Args:
        name: the subtask name.
        threads: one behaviour per thread.
        synchroniser: the one its gates share; it is reset whenever the subtask starts again.

    On FAILURE its feedback message is the failing thread's (so a selector reads the reason off the
    subtask itself).
    """

    def __init__(self, name: str, threads: typing.Sequence[py_trees.behaviour.Behaviour], synchroniser: Synchroniser):
        super().__init__(name=name, policy=py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=True), children=threads)
        self.synchroniser = synchroniser

    def tick(self) -> typing.Iterator[py_trees.behaviour.Behaviour]:
        """Advance the subtask's clock, then tick the threads like a Parallel.

        Yields:
            the behaviours ticked, this one last.
        """
        if self.status != Status.RUNNING:
            self.synchroniser.reset()
        self.synchroniser.passes += 1
        yield from super().tick()

    def terminate(self, new_status: Status) -> None:
        """On FAILURE, say why: the failing thread's message."""
        if new_status == Status.FAILURE and self.current_child is not None:
            self.feedback_message = self.current_child.feedback_message
