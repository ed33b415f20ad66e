"""The failure reasons of the robot's skills: one vocabulary, documented here.

Two kinds:

* **wait** reasons say that the world has to change before the skill can work; they start with
  ``not visible`` or ``blocked`` (:data:`WAIT_PREFIXES`, :func:`is_wait`). A selector defers the subtask
  until something else succeeds instead of counting a failure.
* every other reason is a **real failure**: the skill tried, or knows it cannot succeed.

========================== ========================================================================
reason                     meaning
========================== ========================================================================
``not visible``            (wait) the head camera did not see the object while it looked for it
``blocked: X on top``      (wait) object X lies on the object to lift
``blocked: X beside``      (wait) object X stands so high beside the object to lift that the palm, clear
                           of it, leaves the finger pads too little of the object to grip
``blocked: the A arm in    (wait) the other arm (A) is where this arm would move, and is busy there
the way``
``too heavy``              the object weighs more than the arm's payload (:data:`robot_sim.grasp.MAX_PAYLOAD`)
``too wide``               the object is wider than the open gripper across both of its sides
``too thin``               the object is thinner than the finger pads can grip above its support
``unreachable``            the arm's IK does not reach a pose of the skill (approach, grasp, lift,
                           transport, release)
``unreachable by either``  no arm reaches both the grasp and the drop poses (arm choice)
``arm``
``slipped``                the object left the fingers (during the grasp, the lift or the transport)
``timeout``                the skill did not finish within its time limit
``not held``               a drop or hold of an object that the hand does not hold
``no free hand``           every arm is busy (misuse: a skill started without an arm to use)
``missed the box``         after release the object does not rest in the box
``cancelled``              the skill was halted from outside (a behaviour tree's ``terminate``)
========================== ========================================================================

A skill that fails after its object left the table puts the object down first (see
:mod:`robot_sim.place`), so its reason is the first real cause, never a consequence such as ``no free hand``.
"""

from __future__ import annotations

NOT_VISIBLE = "not visible"
TOO_HEAVY = "too heavy"
TOO_WIDE = "too wide"
TOO_THIN = "too thin"
UNREACHABLE = "unreachable"
UNREACHABLE_BY_EITHER_ARM = "unreachable by either arm"
SLIPPED = "slipped"
TIMEOUT = "timeout"
NOT_HELD = "not held"
NO_FREE_HAND = "no free hand"
MISSED_BOX = "missed the box"
CANCELLED = "cancelled"

#: Reasons starting with one of these mean "wait until the world changes", not a failure.
WAIT_PREFIXES = ("not visible", "blocked")

#: Reasons that no retry at the same instant can change: the object or the layout rules the skill out.
DETERMINISTIC = frozenset({TOO_HEAVY, TOO_WIDE, TOO_THIN, UNREACHABLE, UNREACHABLE_BY_EITHER_ARM})


def blocked(other: str) -> str:
    """The failure reason of lifting an object with ``other`` lying on it."""
    return f"blocked: {other} on top"


def beside(other: str) -> str:
    """The failure reason of lifting an object that ``other``, standing beside it, keeps the hand off."""
    return f"blocked: {other} beside"


def arm_in_the_way(side: str) -> str:
    """The failure reason of a move that the other arm, ``side``, stands in the way of."""
    return f"blocked: the {side} arm in the way"


def is_wait(reason: str) -> bool:
    """Whether ``reason`` means "wait until the world changes" (``not visible``, ``blocked: ...``)."""
    return reason.startswith(WAIT_PREFIXES)
