"""Run-time hand allocation: each thread of a subtask works with an arm chosen when the thread starts.

The task model abstracts hands away (DESIGN.md), so the tree decides them at run time. A
:class:`HandSlot` is what a skill factory receives as ``hand``: a placeholder, empty when the tree is
built, that holds the arm while its thread runs. A thread is a :class:`~bt_nodes.subtask.Thread` (a memory Sequence) whose
first child, :class:`AcquireHand`, takes a free arm (waiting, RUNNING, while none is free) and whose
``terminate`` gives it back (:func:`release_hand`), whatever the outcome. A skill that must use a given arm says so when it is
built (``hand.prefer = "left"``); a skill that picks its own arm may ignore the slot.

Arms are chosen at run time by a skill library that knows its robot: when it builds a thread's skills it
may set ``hand.rank``, a callable that, when the thread starts, gets the robot's arms and returns an
:class:`ArmChoice`, the arms that can do the thread, best first (from IK reachability, say), or none and
the reason (``"unreachable by either arm"``); the thread then takes the best free one, waits while the
able arms are busy (asking ``rank`` again only when an arm is taken or given back), or fails with that
reason. Without ``rank`` a thread takes the first free arm.

Blackboard: ``/hands/holders`` (:data:`HANDS_NAMESPACE`) is a dict arm -> the label of the slot holding
it (None when free), shared by every thread of every tree in the process.
"""

from __future__ import annotations

import dataclasses
import typing

import py_trees
from py_trees.common import Access, Status

HANDS_NAMESPACE = "/hands"
"""Blackboard namespace of the hand table (key ``holders``)."""

DEFAULT_ARMS = ("right", "left")
"""The arms of a bimanual robot, in order of preference."""


@dataclasses.dataclass(frozen=True)
class ArmChoice:
    """What a slot's ``rank`` says: the arms able to do the thread, best first; when none, why not."""

    arms: tuple[str, ...]
    reason: str = ""


ArmRanking = typing.Callable[[typing.Sequence[str]], ArmChoice]
"""``rank(arms) -> ArmChoice``: called with the robot's arms when a thread is about to take one."""


class HandSlot:
    """The arm one thread works with: None until the thread has acquired one.

    Args:
        label: names the thread in the hand table and in messages (``"soy_milk"``, ``"muesli thread 2"``).
        arms: the arms this thread may use, in order of preference.
        prefer: an arm a skill requires; the thread then waits for that arm.
        rank: chooses the arms at run time (see the module documentation); ``prefer`` overrides it.

    Attributes:
        side: the arm held now (``"left"``/``"right"``), or None.
    """

    def __init__(self, label: str, arms: typing.Sequence[str] = DEFAULT_ARMS, prefer: str | None = None, rank: ArmRanking | None = None):
        self.label = label
        self.arms = tuple(arms)
        self.prefer = prefer
        self.rank = rank
        self.side: str | None = None

    def __repr__(self) -> str:
        return f"HandSlot({self.label!r}, side={self.side!r})"


def hand_table(behaviour: py_trees.behaviour.Behaviour) -> py_trees.blackboard.Client:
    """The behaviour's client of the hand table, with write access."""
    client = behaviour.attach_blackboard_client(name=behaviour.name, namespace=HANDS_NAMESPACE)
    client.register_key("holders", access=Access.WRITE)
    return client


def _holders(client: py_trees.blackboard.Client, arms: typing.Sequence[str]) -> dict[str, str | None]:
    holders = dict(client.get("holders")) if client.exists("holders") else {}
    for arm in arms:
        holders.setdefault(arm, None)
    return holders


class AcquireHand(py_trees.behaviour.Behaviour):
    """Take a free arm for a slot: SUCCESS once held, RUNNING while none (or not the preferred one) is free.

    FAILURE when the slot prefers an arm the robot does not have, or when its ``rank`` finds no arm able
    to do the thread (the feedback message is the ranking's reason).

    Args:
        slot: the slot to fill.
        name: the behaviour name (default ``"acquire hand"``).
    """

    def __init__(self, slot: HandSlot, name: str = "acquire hand"):
        super().__init__(name=name)
        self.slot = slot
        self._table = hand_table(self)
        self._ranked: tuple[dict[str, str | None], ArmChoice] | None = None

    def initialise(self) -> None:
        self._ranked = None

    def _rank(self, holders: dict[str, str | None]) -> ArmChoice:
        """The slot's ranking, asked again only when an arm was taken or given back since the last ask
        (a ranking may be costly, IK say, and a thread may wait many ticks for its arm)."""
        if self._ranked is None or self._ranked[0] != holders:
            self._ranked = (dict(holders), self.slot.rank(self.slot.arms))
        return self._ranked[1]

    def update(self) -> Status:
        """Hold an arm, or say which arms are busy and with what."""
        holders = _holders(self._table, self.slot.arms)
        if self.slot.side is not None and holders.get(self.slot.side) == self.slot.label:
            return Status.SUCCESS
        if self.slot.prefer is not None and self.slot.prefer not in self.slot.arms:
            self.feedback_message = f"no arm {self.slot.prefer!r} (arms: {', '.join(self.slot.arms)})"
            return Status.FAILURE
        wanted = [self.slot.prefer] if self.slot.prefer else list(self.slot.arms)
        if self.slot.prefer is None and self.slot.rank is not None:
            choice = self._rank(holders)
            wanted = [arm for arm in choice.arms if arm in self.slot.arms]
            if not wanted:
                self.feedback_message = choice.reason or f"no arm can do {self.slot.label}"
                return Status.FAILURE
        for arm in wanted:
            if holders.get(arm) is None:
                holders[arm] = self.slot.label
                self._table.set("holders", holders)
                self.slot.side = arm
                self.feedback_message = f"{self.slot.label} uses the {arm} arm"
                return Status.SUCCESS
        busy = ", ".join(f"{arm}: {holders[arm]}" for arm in wanted)
        self.feedback_message = f"waiting for a free arm ({busy})"
        return Status.RUNNING


def switch_hand(table: py_trees.blackboard.Client, slot: HandSlot, arm: str) -> bool:
    """Move the slot to ``arm`` (a hand-over: the thread goes on with the other arm) when ``arm`` is free,
    giving back the arm it held; False, changing nothing, while ``arm`` is held by another slot."""
    holders = _holders(table, slot.arms)
    if holders.get(arm) not in (None, slot.label):
        return False
    if slot.side is not None and holders.get(slot.side) == slot.label:
        holders[slot.side] = None
    holders[arm] = slot.label
    table.set("holders", holders)
    slot.side = arm
    return True


def release_hand(table: py_trees.blackboard.Client, slot: HandSlot) -> None:
    """Give the slot's arm back (when the slot still holds it) and empty the slot; a thread's ``terminate``
    calls it on any outcome (done, failed or halted)."""
    side = slot.side
    if side is None:
        return
    holders = _holders(table, slot.arms)
    if holders.get(side) == slot.label:
        holders[side] = None
        table.set("holders", holders)
    slot.side = None
