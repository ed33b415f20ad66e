"""Hand-overs: an object that one arm lifts but cannot drop into the box, and that the other arm could drop
but cannot lift where it lies (beyond its reach, or the first arm idles in its way there), goes through a
*relay*: the first arm puts it down on a free spot of the table from which the second lifts it and drops it.

:func:`plan_relay` finds the relay, as arm choice asks it (:class:`tasks.cleanup.skills.ArmChooser`), and
:class:`HandOver` is the skill that carries it out, in place of the thread's drop: a
:class:`robot_sim.place.Place` at the relay by the giving arm, then a :class:`robot_sim.skills.Lift` and a
:class:`tasks.cleanup.drop.Drop` by the taking arm, each judged by the camera and the contacts as on their
own. So the subtask is one attempt, and the thread borrows the taking arm for the second half (its
behaviour takes it in the hand table). A relay spot is free (nothing the camera sees, the box and the
parked hands keep :data:`RELAY_CLEARANCE` away; the table's edge too), as near the middle between the
arms as can be, and both
answers come from the same IK checks as every skill's (:func:`tasks.cleanup.doable.pick_and_drop`,
:func:`robot_sim.place.plan_place`), on the object as it would rest there.
"""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np

from robot_sim import skills as sim_skills
from robot_sim.arm import SIDES, other_arm
from robot_sim.carry import fixture_top_under
from robot_sim.perception import Observation
from robot_sim.place import PUT_DOWN_CLEARANCE, Place, PlaceTarget, plan_place
from robot_sim.reach import under_parked_hand
from robot_sim.robot import Robot
from tasks.cleanup.doable import pick_and_drop
from tasks.cleanup.drop import Drop, Footprint

#: Grid step (m) of the relay spots tried, and how far (m) at most from the point midway between the two
#: arms' ready grip-site positions they lie (both arms reach there).
RELAY_STEP, RELAY_RADIUS = 0.04, 0.30
#: Free margin (m) round the object's footprint at a relay spot (the open pads need room to come down).
RELAY_CLEARANCE = 0.05
#: How many free spots, nearest the middle first, are checked with the IK before there is no relay.
RELAY_CANDIDATES = 10


@dataclasses.dataclass(frozen=True)
class Relay:
    """A hand-over of ``object``: ``giver`` puts it down at ``target``, ``taker`` lifts it there and drops it."""

    object: str
    giver: str
    taker: str
    target: PlaceTarget


def relay_spots(robot: Robot, obs: Observation) -> list[tuple[float, float]]:
    """Free spots (x, y) of the table for the object seen as ``obs``, at its yaw, within :data:`RELAY_RADIUS`
    of the point midway between the arms' ready grip-site positions, the nearest first (see the module
    documentation)."""
    table = robot.world.scene.table
    size = (float(obs.size[0]) + 2 * RELAY_CLEARANCE, float(obs.size[1]) + 2 * RELAY_CLEARANCE)
    reach = np.hypot(*size) / 2  # the spot's footprint, at any yaw, stays on the table
    (cx, cy), (sx, sy) = table.centre, table.size
    middle = np.mean([arm.pose_of(arm.arm.rest)[0][:2] for arm in robot.arms.values()], axis=0)
    parked = [robot.parked_hand(side) for side in SIDES]
    top = float(obs.size[2]) + table.height
    spots = []
    for x in np.arange(cx - sx / 2 + reach, cx + sx / 2 - reach + 1e-9, RELAY_STEP):
        for y in np.arange(cy - sy / 2 + reach, cy + sy / 2 - reach + 1e-9, RELAY_STEP):
            if np.hypot(x - middle[0], y - middle[1]) > RELAY_RADIUS:
                continue
            rect = ((float(x), float(y)), size, float(obs.yaw))
            if robot.top_under(rect, exclude=obs.name) > table.height or fixture_top_under(robot, rect) > table.height:
                continue
            if any(under_parked_hand(p, rect, top) for p in parked):
                continue
            spots.append((float(np.hypot(x - middle[0], y - middle[1])), float(x), float(y)))
    return [(x, y) for _, x, y in sorted(spots)]


def plan_relay(robot: Robot, obs: Observation, giver: str) -> Relay | None:
    """The relay through which ``giver``, which lifts the object seen as ``obs`` (but cannot drop it), hands
    it to the other arm; None when there is none."""
    taker = other_arm(giver)
    lifted = pick_and_drop(robot, giver, obs, drops=False)
    if lifted is None:
        return None
    plan = sim_skills.plan_lift(robot, obs)
    grip = sim_skills.held_grasp(obs, plan)
    table = robot.world.scene.table.height
    for x, y in relay_spots(robot, obs)[:RELAY_CANDIDATES]:
        target = PlaceTarget(np.array([x, y, table + plan.depth + PUT_DOWN_CLEARANCE]), plan.yaw)
        if plan_place(robot, giver, lifted.q, plan.lifted, grip, [target]) is None:
            continue
        there = dataclasses.replace(obs, position=np.array([x, y, table + float(obs.size[2]) / 2]))
        if sim_skills.held_off_by(robot, there, sim_skills.plan_lift(robot, there)):
            continue
        if pick_and_drop(robot, taker, there) is not None:
            return Relay(obs.name, giver, taker, target)
    return None


class HandOver(sim_skills.Skill):
    """Put the held object down at the relay with the giving arm, then lift it there and drop it into the box
    with the taking arm (the module documentation). ``hand`` is the arm at work: the giver, then the taker.

    Args:
        robot: the robot.
        relay: the hand-over.
        taken: footprints in the box promised to another drop, not to be used.
        take: asked, once the object lies at the relay, whether the taking arm may start (a thread takes it
            in the hand table); the skill waits (``waiting for the A arm``) while it says no.

    Attributes:
        done: the parts that ended, in order: (``put down``, ``lift`` or ``drop``; the skill, which knows its
            arm; the simulated time it ended).
    """

    timeout = math.inf  # each part keeps its own time limit
    first_phase = "put down"

    def __init__(self, robot: Robot, relay: Relay, taken: typing.Sequence[Footprint] = (),
                 take: typing.Callable[[], bool] = lambda: True):
        super().__init__(robot, relay.object, relay.giver)
        self.relay, self.taken, self.take = relay, list(taken), take
        self.part: sim_skills.Skill = Place(robot, relay.object, relay.giver, [relay.target])
        self.done: list[tuple[str, sim_skills.Skill, float]] = []

    @property
    def doing(self) -> str:
        """``put down by the right arm (carry)``, ``waiting for the left arm``, ``lift by the left arm (approach)``."""
        if self.phase == "waiting":
            return f"waiting for the {self.relay.taker} arm"
        return f"{self.phase} by the {self.hand} arm ({self.part.doing})"

    def step(self) -> sim_skills.Status:
        if self.status is not sim_skills.Status.RUNNING:
            return self.status
        if self.phase == "waiting":
            if self.take():
                self.hand = self.relay.taker
                self.part = sim_skills.Lift(self.robot, self.object, self.relay.taker)
                self._enter("lift")
            return self.status
        status = self.part.step()
        if status is sim_skills.Status.RUNNING:
            return status
        self.done.append((self.phase, self.part, self.robot.time))
        if status is sim_skills.Status.FAILURE:
            self.hand = self.part.hand
            self._fail(self.part.reason)
        elif self.phase == "put down":
            self._enter("waiting")
            return self.step()
        elif self.phase == "lift":
            self.part = Drop(self.robot, self.object, self.relay.taker, taken=self.taken)
            self._enter("drop")
        else:
            self._succeed()
        return self.status

    def cancel(self) -> None:
        if self.status is sim_skills.Status.RUNNING:
            if self.phase != "waiting":
                self.part.cancel()
                self.hand = self.part.hand
            self._fail(sim_skills.CANCELLED)

    def abandon(self, reason: str) -> None:
        """Give up before the put-down (as :meth:`robot_sim.place.Place.abandon`)."""
        self.part.abandon(reason)
