"""``place``: put a held object down at a pose, as a non-blocking state machine (see :mod:`robot_sim.skills`).

The skill chooses nothing for the task: the places come from the caller, best first, as
:class:`PlaceTarget` (the grip-site position of the release and the gripper yaw there), either as a list
given to :class:`Place` or from a subclass' :meth:`Place.candidates` (asked again on every re-aim, so that it
can answer from the world as it is then). A task's placing skill (a drop into a container of the task's
arena, in the task layer) is such a subclass, and says with :meth:`Place._settled` whether the object
ended where it should, asked once the released object is still (or after :data:`SETTLE_WAIT`).
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass

import numpy as np

from robot_sim import grasp as grasping
from robot_sim.arm import MAX_OPENING
from robot_sim.carry import clear_way
from robot_sim.control import top_down
from robot_sim.reach import reach
from robot_sim.reasons import CANCELLED, NOT_HELD, SLIPPED, UNREACHABLE
from robot_sim.robot import Grasp, Robot
from robot_sim.skills import APPROACH_HEIGHT, SPEED_LOWER, Skill

#: The fingers open this much (m) wider than the object to let it go.
RELEASE_OPENING = 0.02
#: Simulated seconds the open hand waits before it retreats.
RELEASE_TIME = 0.4
#: After the retreat, the skill waits up to this many simulated seconds for the released object to be still
#: before it judges where the object ended (it may still slide off a pile or tip over a rim).
SETTLE_WAIT = 1.0
#: A carry that stalls short of its place aims again at another place this many times before it fails.
REAIMS = 2
#: A place within this distance (m) of a release position tried before counts as tried.
SPREAD = 0.04
#: The whole skill fails with ``timeout`` after this many simulated seconds.
PLACE_TIMEOUT = 10.0
#: A put-down (recovery) releases the object this far (m) above where it was lifted from; it has this long (s).
PUT_DOWN_CLEARANCE = 0.004
RECOVERY_TIMEOUT = 8.0


@dataclass(frozen=True)
class PlaceTarget:
    """Where a held object is let go: the grip-site position of the ``release`` and the gripper ``yaw`` there."""

    release: np.ndarray
    yaw: float


def plan_place(robot: Robot, hand: str, q0: np.ndarray, start: np.ndarray, grip: Grasp,
               targets: typing.Iterable[PlaceTarget], tried: typing.Sequence[np.ndarray] = (), spread: float = SPREAD):
    """The first of ``targets`` that the arm reaches from posture ``q0`` (grip site at ``start``) carrying
    ``grip``, not within ``spread`` of a release position ``tried`` before, with its via-points
    (:func:`robot_sim.carry.clear_way`: position and rotation each) and the reach; None when it reaches none."""
    arm = robot.arms[hand]
    start_rot = arm.pose_of(q0)[1]
    for target in targets:
        if any(np.linalg.norm(target.release[:2] - t[:2]) < spread for t in tried):
            continue
        path = clear_way(robot, start, start_rot, target.release, top_down(target.yaw), grip.depth, grip.object)
        answer = reach(robot.model, arm.scratch, arm.arm, path, q0)
        if answer.reachable:
            return target, path, answer
    return None


class Place(Skill):
    """Carry a held object to a place, release it there and retreat to the park posture.

    Args:
        robot: the robot.
        name: the object; it must be held (by ``hand`` when given).
        hand: the holding hand, or None to use whichever holds ``name``.
        targets: the places to try, best first (a subclass may answer :meth:`candidates` instead).

    The carry goes through via-points above what lies on the way. A carry that stalls short of its place
    aims again, from where the arm is, at the best place not tried yet (up to :data:`REAIMS` times). When
    the skill fails with the object still held (``unreachable``, ``timeout``), it first puts the object back
    where it was lifted from and opens the hand, then fails with that first cause: the arm is free.

    Once started it knows ``target`` (the place it aims at), ``path`` (via-points: position and rotation),
    ``release`` and ``yaw``.
    """

    timeout = PLACE_TIMEOUT
    #: See :data:`SPREAD`.
    spread = SPREAD

    def __init__(self, robot: Robot, name: str, hand: str | None = None, targets: typing.Sequence[PlaceTarget] = ()):
        super().__init__(robot, name, hand)
        self.targets, self.tried = list(targets), []

    def candidates(self, gripper_yaw: float) -> typing.Sequence[PlaceTarget]:
        """The places to try now, best first, for the object held with the gripper at ``gripper_yaw``."""
        return self.targets

    def _settled(self) -> str:
        """Called after the release and retreat, once the object is still (or :data:`SETTLE_WAIT` has passed):
        why the object did not end where it should ('' when it did)."""
        return ""

    def _start(self) -> None:
        holder = self.robot.holder(self.object)
        if holder is None or (self.hand is not None and holder != self.hand):
            self._fail(NOT_HELD)
            return
        self.hand = holder
        arm = self.robot.arms[self.hand]
        if not self.robot.holding(self.hand, self.object):
            self._lost()
            return
        self.grip = self.robot.held[self.hand]
        self.rot = arm.commanded_pose()[1]
        if not self._aim():
            self._halt(UNREACHABLE)

    def _aim(self) -> bool:
        """Start the carry from the commanded posture to the best reachable place not tried yet; False when
        the arm reaches none."""
        arm = self.robot.arms[self.hand]
        pos, rot = arm.commanded_pose()
        planned = plan_place(self.robot, self.hand, arm.q, pos, self.grip, self.candidates(math.atan2(-rot[0, 1], rot[1, 1])),
                             self.tried, self.spread)
        if planned is None:
            return False
        self.target, self.path, _ = planned
        self.tried.append(self.target.release)
        self.release, self.yaw = self.target.release, self.target.yaw
        self.rot = top_down(self.yaw)
        self._go("carry", self.path, "lower", last_speed=SPEED_LOWER)
        return True

    def _lost(self) -> None:
        self.robot.held.pop(self.hand, None)
        self.robot.arms[self.hand].set_opening(MAX_OPENING)
        self._fail(SLIPPED)

    def _moving_ok(self) -> bool:
        if self.robot.holder(self.object) == self.hand and not self.robot.holding(self.hand, self.object):
            self._lost()
            return False
        return True

    def _lower(self) -> None:
        self.robot.arms[self.hand].set_opening(self.grip.width + RELEASE_OPENING)  # not against what lies beside
        self.robot.arms[self.hand].payload = 0.0
        self.robot.held.pop(self.hand)
        self._enter("release")

    def _release(self) -> None:
        if self._in_phase() >= RELEASE_TIME:
            pos, _ = self.robot.arms[self.hand].commanded_pose()
            self.robot.arms[self.hand].move_to(pos + [0, 0, APPROACH_HEIGHT], self.rot)
            self._enter("retreat")

    def _retreat(self) -> None:
        if not self.robot.arms[self.hand].move_done():
            return
        arm = self.robot.arms[self.hand]
        park, rot = arm.pose_of(arm.arm.park)
        pos, _ = arm.commanded_pose()
        self.robot.send_home(self.hand, clear_way(self.robot, pos, self.rot, park, rot, grasping.PAD_TIP_BELOW_SITE, ""))
        if self.cause:
            self._fail(self.cause)
            return
        self._enter("settle")

    def _settle(self) -> None:
        if self._in_phase() < SETTLE_WAIT and not self.robot.world.still(self.object):
            return
        missed = self._settled()
        if missed:
            self._fail(missed)
            return
        self._succeed()

    # -- recovery -----------------------------------------------------------------------------------

    cause = ""

    def _halt(self, reason: str) -> None:
        """A carry that stalls aims at another place; a failure while the object is held puts it back first
        (unless halted from outside); when putting it back fails too, the hand lets it go where it is, so
        that the arm is free."""
        if reason == UNREACHABLE and self.phase == "carry" and not self.cause and len(self.tried) <= REAIMS \
                and self.robot.holder(self.object) == self.hand:
            self.robot.arms[self.hand].stop()
            self._route = []
            if self._aim():
                return
        if self.cause and self.robot.holder(self.object) == self.hand:
            self.robot.held.pop(self.hand)
            self.robot.arms[self.hand].set_opening(self.grip.width + RELEASE_OPENING)
            super()._halt(self.cause)
            return
        if reason == CANCELLED or self.cause or self.hand is None or self.robot.holder(self.object) != self.hand:
            super()._halt(self.cause or reason)
            return
        self.cause = reason
        self.timeout = self._in_total() + RECOVERY_TIMEOUT
        arm = self.robot.arms[self.hand]
        arm.stop()
        pos, _ = arm.commanded_pose()
        back = self.grip.origin + [0, 0, PUT_DOWN_CLEARANCE]
        path = clear_way(self.robot, pos, self.rot, back, self.rot, self.grip.depth, self.object)
        if not self._reachable(*path):
            # cannot put it back: straight down onto the table where it is, or released where it is
            table = self.robot.world.scene.table.height
            down = np.array([pos[0], pos[1], table + self.grip.depth + PUT_DOWN_CLEARANCE])
            path = [(down, self.rot)] if self._reachable((down, self.rot)) else [(pos, self.rot)]
        self._go("put back", path, "lower", last_speed=SPEED_LOWER)

    def abandon(self, reason: str) -> None:
        """Give up before the carry (the way to every place is barred): put the object back where it was
        lifted from, as after a failed carry, then fail with ``reason``."""
        holder = self.robot.holder(self.object)
        if holder is None or (self.hand is not None and holder != self.hand):
            self._fail(NOT_HELD)
            return
        self.hand, self.grip = holder, self.robot.held[holder]
        self.rot = self.robot.arms[holder].commanded_pose()[1]
        if self.started is None:
            self.started = self._phase_start = self.robot.time
        self._halt(reason)

    def _in_total(self) -> float:
        return self.robot.time - (self.started if self.started is not None else self.robot.time)
