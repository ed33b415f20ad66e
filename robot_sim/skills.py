"""Skills as non-blocking state machines: ``locate``, ``lift`` and ``drop`` into the box.

The caller owns the clock: it calls :meth:`Skill.step` once per control tick (the skill decides and sets the
arm's targets) and then :meth:`robot_sim.robot.Robot.tick` (IK, servos, physics). A skill ends in SUCCESS or in
FAILURE with a reason from the one vocabulary of :mod:`robot_sim.reasons`.

A skill knows an object's pose only from what the head camera sees (:meth:`Robot.look`); it learns what it
holds and what lies on top from contacts. A skill that cannot see its object keeps looking for
:data:`LOOK_TIME` simulated seconds before it fails ``not visible``, as a real robot would look for a
moment before giving up (so that retries are spread in simulated time, not stacked on one instant).
Grasp poses come from the object's geometry (:mod:`robot_sim.grasp`); every move is checked with the same
IK reachability as arm choice (:mod:`robot_sim.reach`) before the arm moves.
"""

from __future__ import annotations

import enum

import numpy as np

from robot_sim import grasp as grasping
from robot_sim.arm import MAX_OPENING
from robot_sim.perception import Observation
from robot_sim.reach import reach
from robot_sim.reasons import (  # noqa: F401  (the vocabulary, re-exported for skill users)
    CANCELLED,
    MISSED_BOX,
    NO_FREE_HAND,
    NOT_HELD,
    NOT_VISIBLE,
    SLIPPED,
    TIMEOUT,
    UNREACHABLE,
    UNREACHABLE_BY_EITHER_ARM,
    blocked,
)
from robot_sim.robot import Grasp, Robot

#: Opening (m) beyond the object's width while approaching.
OPEN_MARGIN = grasping.OPEN_MARGIN
APPROACH_HEIGHT = grasping.APPROACH_HEIGHT
#: The held object's bottom clears the box rim by this much (m) before release.
RIM_CLEARANCE = 0.03
#: Sideways spacing (m) of the drop spots in the box.
DROP_SPACING = 0.12
#: Within this distance (m) of the end of a move the arm counts as arrived.
ARRIVED = 0.008
CLOSE_MIN_TIME, CLOSE_MAX_TIME = 0.3, 0.8
RELEASE_TIME = 0.4
#: Simulated seconds a skill keeps looking for an object it cannot see before it fails ``not visible``.
LOOK_TIME = 0.5
#: The whole skill fails with ``timeout`` after this many simulated seconds.
LIFT_TIMEOUT = 10.0
DROP_TIMEOUT = 10.0


class Status(enum.Enum):
    RUNNING = "running"
    SUCCESS = "success"
    FAILURE = "failure"


class Skill:
    """A state machine stepped by the caller, ending in SUCCESS or FAILURE with a reason.

    A subclass has one method ``_<phase>`` per phase (``_looking``, ``_approach``, ...); :meth:`step` calls
    the current one, starting from ``first_phase``.

    Attributes:
        status: RUNNING until the skill ends.
        reason: why it failed ('' otherwise).
        phase: what it does now (for feedback).
        hand: the arm it uses, once chosen.
        started: simulated time of the first step.
    """

    timeout = 10.0
    #: The phase a skill starts in.
    first_phase = "start"

    def __init__(self, robot: Robot, name: str, hand: str | None = None):
        self.robot, self.object, self.hand = robot, name, hand
        self.status = Status.RUNNING
        self.reason = ""
        self.phase = self.first_phase
        self.started: float | None = None
        self._phase_start = 0.0

    def step(self) -> Status:
        """Decide and set targets for this control tick; never advances the simulation."""
        if self.status is not Status.RUNNING:
            return self.status
        now = self.robot.time
        if self.started is None:
            self.started = self._phase_start = now
        elif now - self.started > self.timeout:
            self._halt(TIMEOUT)
            return self.status
        getattr(self, "_" + self.phase)()  # the method of the current phase
        return self.status

    def cancel(self) -> None:
        """Stop where the arm is (a halted skill ends in FAILURE ``cancelled``)."""
        if self.status is Status.RUNNING:
            self._halt(CANCELLED)

    def _halt(self, reason: str) -> None:
        """Fail with ``reason``, the arm stopping where it is (not finishing the move it was making)."""
        if self.hand is not None:
            self.robot.arms[self.hand].stop()
        self._fail(reason)

    def _enter(self, phase: str) -> None:
        self.phase = phase
        self._phase_start = self.robot.time

    def _in_phase(self) -> float:
        return self.robot.time - self._phase_start

    def _look(self) -> Observation | None:
        """The object as the camera sees it now; None while it is not seen (FAILURE after :data:`LOOK_TIME`)."""
        obs = self.robot.look(self.object)
        if obs.visible:
            return obs
        if self._in_phase() >= LOOK_TIME - 1e-9:
            self._fail(NOT_VISIBLE)
        return None

    def _fail(self, reason: str) -> Status:
        self.status, self.reason = Status.FAILURE, reason
        return self.status

    def _succeed(self) -> Status:
        self.status = Status.SUCCESS
        return self.status

    def _arrived(self) -> bool:
        arm = self.robot.arms[self.hand]
        return arm.move_done() and arm.tracking_error() < ARRIVED

    def _reachable(self, *poses: tuple[np.ndarray, np.ndarray]) -> bool:
        """Whether IK reaches every pose in turn from the arm's commanded posture."""
        arm = self.robot.arms[self.hand]
        return reach(self.robot.model, arm.scratch, arm.arm, poses, arm.q).reachable


class Locate(Skill):
    """Look for an object with the head camera, for up to :data:`LOOK_TIME`; on SUCCESS ``observation`` holds its pose."""

    timeout = 1.0
    first_phase = "looking"

    def __init__(self, robot: Robot, name: str):
        super().__init__(robot, name)
        self.observation: Observation | None = None

    def _looking(self) -> None:
        obs = self._look()
        if obs is None:
            return
        self.observation = obs
        self._succeed()


def plan_lift(robot: Robot, obs: Observation) -> grasping.GraspPlan:
    """The grasp of a seen object, lifting it clear of the objects around it (via-point above them)."""
    plan = grasping.plan(obs.position, obs.size, obs.yaw, robot.obstacle_top(obs.position, exclude=obs.name))
    assert plan is not None, "checked by grasping.envelope"
    return plan


class Lift(Skill):
    """Locate an object (looking for up to :data:`LOOK_TIME`), check nothing lies on it, grasp it from above
    by friction and lift it.

    Args:
        robot: the robot.
        name: the object.
        hand: ``right`` or ``left``; None picks the free hand with the shorter reach.

    Once started it knows ``grasp_pos``, ``pregrasp``, ``lifted`` (grip-site positions), ``rot`` (the
    gripper orientation) and ``width`` (the width it closes on), all from what the camera saw.
    """

    timeout = LIFT_TIMEOUT
    first_phase = "looking"

    def _looking(self) -> None:
        obs = self._look()
        if obs is None:
            return
        above = self.robot.on_top_of(self.object)
        if above:
            self._fail(blocked(above[0]))
            return
        outside = grasping.envelope(obs.size, self.robot.mass_of(self.object))
        if outside:
            self._fail(outside)
            return
        if self.hand is None:
            hands = self.robot.closest_hands(obs.position)
        else:
            hands = [] if self.hand in self.robot.held else [self.hand]
        if not hands:
            self._fail(NO_FREE_HAND)
            return
        self.plan = plan_lift(self.robot, obs)
        self.rot, self.width = self.plan.rot, self.plan.width
        self.grasp_pos, self.pregrasp, self.lifted = self.plan.grasp, self.plan.pregrasp, self.plan.lifted
        self.grip = Grasp(self.object, self.plan.depth, self.plan.height)
        for hand in hands:
            self.hand = hand
            if self._reachable(*self.plan.poses()):
                break
        else:
            self._fail(UNREACHABLE)
            return
        arm = self.robot.arms[self.hand]
        arm.set_opening(self.width + OPEN_MARGIN)
        arm.move_to(self.pregrasp, self.rot)
        self._enter("approach")

    def _approach(self) -> None:
        if self._arrived():
            self.robot.arms[self.hand].move_to(self.grasp_pos, self.rot, speed=0.15)
            self._enter("descend")

    def _descend(self) -> None:
        if self._arrived():
            self.robot.arms[self.hand].set_opening(0.0)
            self._enter("close")

    def _close(self) -> None:
        t = self._in_phase()
        if t < CLOSE_MIN_TIME:
            return
        if self.robot.holding(self.hand, self.object):
            self.robot.arms[self.hand].move_to(self.lifted, self.rot, speed=0.2)
            self._enter("raise")
        elif t > CLOSE_MAX_TIME:
            self.robot.arms[self.hand].set_opening(self.width + OPEN_MARGIN)
            self._fail(SLIPPED)

    def _raise(self) -> None:
        if not self.robot.holding(self.hand, self.object):
            self.robot.arms[self.hand].set_opening(self.width + OPEN_MARGIN)
            self._fail(SLIPPED)
        elif self.robot.arms[self.hand].move_done():
            if self.robot.supported(self.object):
                self._fail(SLIPPED)  # the fingers slid along it and it never left its support
                return
            self.robot.held[self.hand] = self.grip
            self._succeed()


class Drop(Skill):
    """Carry a held object over the box, release it and retreat to the ready pose.

    Args:
        robot: the robot.
        name: the object; it must be held (by ``hand`` when given).
        hand: the holding hand, or None to use whichever holds ``name``.

    Once started it knows ``spot`` (the box spot it chose), ``over`` and ``release`` (grip-site positions).
    """

    timeout = DROP_TIMEOUT

    def drop_spot(self) -> tuple[int, np.ndarray]:
        """The spot along the box's longer inner side with the lowest pile, and its centre at rim height."""
        box, table = self.robot.world.scene.box, self.robot.world.scene.table
        long_axis = 0 if box.inner_size[0] >= box.inner_size[1] else 1
        slots = max(1, int(box.inner_size[long_axis] // DROP_SPACING))
        i = min(range(slots), key=lambda k: (self.robot.piles.get(k, 0.0), k))
        spot = np.array([box.centre[0], box.centre[1], table.height + box.height])
        spot[long_axis] += (i - (slots - 1) / 2) * DROP_SPACING
        return i, spot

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
        pos, self.rot = arm.commanded_pose()
        self.spot, spot = self.drop_spot()
        self.grip = self.robot.held[self.hand]
        release_z = spot[2] + RIM_CLEARANCE + self.grip.depth
        self.over = np.array([spot[0], spot[1], max(release_z, pos[2])])
        self.release = np.array([spot[0], spot[1], release_z])
        if not self._reachable((self.over, self.rot), (self.release, self.rot)):
            self._fail(UNREACHABLE)
            return
        arm.move_to(self.over, self.rot)
        self._enter("carry")

    def _lost(self) -> None:
        self.robot.held.pop(self.hand, None)
        self.robot.arms[self.hand].set_opening(MAX_OPENING)
        self._fail(SLIPPED)

    def _carry(self) -> None:
        if not self.robot.holding(self.hand, self.object):
            self._lost()
        elif self._arrived():
            self.robot.arms[self.hand].move_to(self.release, self.rot, speed=0.15)
            self._enter("lower")

    def _lower(self) -> None:
        if not self.robot.holding(self.hand, self.object):
            self._lost()
        elif self._arrived():
            self.robot.arms[self.hand].set_opening(MAX_OPENING)
            self.robot.held.pop(self.hand)
            self._enter("release")

    def _release(self) -> None:
        if self._in_phase() >= RELEASE_TIME:
            self.robot.arms[self.hand].move_to(self.release + [0, 0, APPROACH_HEIGHT], self.rot)
            self._enter("retreat")

    def _retreat(self) -> None:
        if not self.robot.arms[self.hand].move_done():
            return
        obs = self.robot.look(self.object)
        box = self.robot.world.scene.box
        if obs.visible and any(abs(obs.position[i] - box.centre[i]) > box.inner_size[i] / 2 for i in range(2)):
            self._fail(MISSED_BOX)
            return
        self.robot.dropped.append(self.object)
        self.robot.piles[self.spot] = self.robot.piles.get(self.spot, 0.0) + self.grip.height
        arm = self.robot.arms[self.hand]
        arm.move_to(*arm.pose_of(arm.arm.rest))
        self._succeed()


def run(robot: Robot, skill: Skill, max_time: float = 30.0) -> Status:
    """Step ``skill`` and the robot until it ends (for scripts and tests; behaviour trees step it themselves)."""
    end = robot.time + max_time
    while skill.step() is Status.RUNNING and robot.time < end:
        robot.tick()
    return skill.status
