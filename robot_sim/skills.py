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
import math
import typing
from dataclasses import dataclass

import numpy as np

from robot_sim import grasp as grasping
from robot_sim.arm import MAX_OPENING
from robot_sim.carry import carry_path, fixture_top_under
from robot_sim.control import top_down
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
from robot_sim.geometry import rects_overlap

#: Opening (m) beyond the object's width while approaching.
OPEN_MARGIN = grasping.OPEN_MARGIN
APPROACH_HEIGHT = grasping.APPROACH_HEIGHT
#: The palm clears the box rim by this much (m) at the release; the object's bottom is released at least
#: this far above the pile below it; the fingers open this much (m) wider than the object to let it go.
RIM_CLEARANCE = 0.01
RELEASE_GAP = 0.005
RELEASE_OPENING = 0.02
#: Grid step (m) of the drop spots in the box; the least gap between a dropped object and a wall, and
#: between dropped objects side by side.
SPOT_STEP = 0.01
SPOT_MARGIN = 0.025
SPOT_GAP = 0.02
#: An object put on what was dropped before needs this share of its footprint on tops level (within
#: :data:`PILE_LEVEL`, m) with the highest one under it.
MIN_SUPPORT, PILE_LEVEL = 0.6, 0.01
#: A spot where the palm, clearing what lies beside it, would release the object this much (m) higher than
#: the rim and the pile under it allow is not used.
MAX_EXTRA_FALL = 0.03
#: How many places in the box a drop tries (best first, this far apart, m) before it fails ``unreachable``.
DROP_CANDIDATES, SPOT_SPREAD = 24, 0.04
#: A carry that stalls short of its place aims again at another place this many times before it fails.
REAIMS = 2
#: Within this distance (m) of the end of a move the arm counts as arrived, horizontally and vertically;
#: a grasp ends within :data:`GRASP_Z_TOLERANCE` in height (the pads of a thin object's grasp are a few
#: millimetres above the table); a via-point counts as passed within :data:`VIA_TOLERANCE`.
ARRIVED = 0.008
ARRIVED_Z = 0.008
GRASP_Z_TOLERANCE = 0.005
VIA_TOLERANCE = 0.025
#: The fingers close at this speed (m/s of opening), so that they meet the object gently and the squeeze
#: builds up; the grasp is judged once the command has closed fully, and fails ``slipped`` when the pads
#: do not both touch the object within :data:`CLOSE_MAX_TIME` (s) after.
CLOSE_SPEED = 0.3
CLOSE_MAX_TIME = 0.5
RELEASE_TIME = 0.4
#: Simulated seconds a skill keeps looking for an object it cannot see before it fails ``not visible``.
LOOK_TIME = 0.5
#: The whole skill fails with ``timeout`` after this many simulated seconds.
LIFT_TIMEOUT = 10.0
DROP_TIMEOUT = 10.0
#: A move whose reference has ended but whose arm stays short of it this long (s) fails ``unreachable``.
STALL_TIME = 0.6
#: Speeds (m/s) of the carry and of the last, lowering move before a release.
SPEED_CARRY, SPEED_LOWER = 0.35, 0.15
#: A put-down (recovery) releases the object this far (m) above where it was lifted from; it has this long (s).
PUT_DOWN_CLEARANCE = 0.004
RECOVERY_TIMEOUT = 8.0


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
        self._stalled_since: float | None = None
        self._route: list[tuple[np.ndarray, float]] = []  # via-points still to go, with their speeds
        self._then = ""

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
        if self._route:
            self._follow()
        else:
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
        if self.hand is not None and self.hand not in self.robot.held:
            self.robot.arms[self.hand].payload = 0.0  # nothing in the hand any more
        self.status, self.reason = Status.FAILURE, reason
        return self.status

    def _succeed(self) -> Status:
        self.status = Status.SUCCESS
        return self.status

    def _arrived(self, tolerance: float = ARRIVED, z_tolerance: float = ARRIVED_Z) -> bool:
        """Whether the arm reached the end of its move; fails ``unreachable`` when it stalls short of it for
        :data:`STALL_TIME` after the reference ended (the arm cannot get there)."""
        arm = self.robot.arms[self.hand]
        if not arm.move_done():
            self._stalled_since = None
            return False
        error = arm.tracking_error_xyz()
        if np.hypot(error[0], error[1]) < tolerance and abs(error[2]) < z_tolerance:
            self._stalled_since = None
            return True
        if self._stalled_since is None:
            self._stalled_since = self.robot.time
        elif self.robot.time - self._stalled_since >= STALL_TIME:
            self._halt(UNREACHABLE)
        return False

    def _go(self, phase: str, path: list[np.ndarray], then: str, last_speed: float | None = None, last_z_tolerance: float = ARRIVED_Z) -> None:
        """Move through the via-points ``path`` (at orientation ``self.rot``), shown as ``phase``; on arrival
        at the last one, enter phase ``then``. ``last_speed`` slows the last move (a descent) and
        ``last_z_tolerance`` says how close in height it has to end (a grasp of a thin object: closer).

        The via-points before the last one count as reached within :data:`VIA_TOLERANCE`: they only have to
        keep the hand above what lies below."""
        n = len(path)
        self._route = [
            (np.asarray(p, float), SPEED_CARRY if i < n - 1 or last_speed is None else last_speed,
             (VIA_TOLERANCE, VIA_TOLERANCE) if i < n - 1 else (ARRIVED, last_z_tolerance))
            for i, p in enumerate(path)
        ]
        self._then = then
        self._enter(phase)
        pos, speed, _ = self._route[0]
        self.robot.arms[self.hand].move_to(pos, self.rot, speed=speed)

    def _follow(self) -> None:
        if not self._moving_ok():
            self._route = []
            return
        if self._arrived(*self._route[0][2]):
            self._route.pop(0)
            if self._route:
                pos, speed, _ = self._route[0]
                self.robot.arms[self.hand].move_to(pos, self.rot, speed=speed)
            else:
                self._enter(self._then)
        if self.status is not Status.RUNNING:
            self._route = []

    def _moving_ok(self) -> bool:
        """Checked every tick of a move; False ends the move (the method has failed the skill)."""
        return True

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
    """The grasp of a seen object, lifting it off its support (a carry that follows rises above what lies
    on its way).

    The pad tips stay clear of the highest top under the open pads (the table, the object below, a
    neighbour: :func:`robot_sim.grasp.grasp_height`). Of the directions the fingers may close along, the
    one whose palm stays clear of the neighbours' tops and of the fixture's walls, and whose pads grip the most of
    the object's height (or, when none does, the one with the least of both in the way) is taken, the
    object's y side first."""
    options = []
    for k, (grip_yaw, width) in enumerate(grasping.grip_directions(obs.size, obs.yaw, obs.shape)):
        pads = grasping.pad_rectangles(obs.position, grip_yaw, width + OPEN_MARGIN)
        support = max(max(robot.top_under(r, exclude=obs.name), fixture_top_under(robot, r)) for r in pads)
        plan = grasping.plan(obs.position, obs.size, obs.yaw, direction=k, shape=obs.shape, support_z=support)
        palm_bottom = plan.grasp[2] + grasping.PALM_ABOVE_SITE
        palm = grasping.palm_rectangle(plan.grasp, plan.yaw)
        under = max(robot.top_under(palm, exclude=obs.name), fixture_top_under(robot, palm))
        raised = max(0.0, support - (obs.position[2] - obs.size[2] / 2))  # of the object's height the pads miss
        options.append((max(0.0, under - palm_bottom) + raised, k, plan))
    assert options, "checked by grasping.envelope"
    return min(options, key=lambda o: (o[0], o[1]))[2]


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
        if any(self.robot.going_home(s) for s in self.robot.free_hands() if s != self.hand):
            self._enter("looking")  # the other arm's way to its park posture may cross this one's: wait
            return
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
        self.grip = Grasp(self.object, self.plan.depth, self.plan.height, self.plan.grasp.copy(),
                          tuple(float(v) for v in obs.size), obs.shape, float(obs.yaw - self.plan.yaw), self.plan.width)
        for hand in hands:
            self.hand = hand
            start, _ = self.robot.arms[hand].commanded_pose()
            path = carry_path(self.robot, start, self.pregrasp, grasping.PAD_TIP_BELOW_SITE, self.object) + [self.grasp_pos]
            if self._reachable(*[(p, self.rot) for p in path], (self.lifted, self.rot)):
                break
        else:
            self._fail(UNREACHABLE)
            return
        self.robot.arms[self.hand].set_opening(self.width + OPEN_MARGIN)
        self._go("approach", path, "grip", last_speed=SPEED_LOWER, last_z_tolerance=GRASP_Z_TOLERANCE)

    def _grip(self) -> None:
        self.robot.arms[self.hand].set_opening(0.0, speed=CLOSE_SPEED)
        self._enter("close")

    def _close(self) -> None:
        t = self._in_phase() - (self.width + OPEN_MARGIN) / CLOSE_SPEED  # since the command closed fully
        if t < 0.0:
            return
        if self.robot.holding(self.hand, self.object):
            arm = self.robot.arms[self.hand]
            arm.payload = self.robot.mass_of(self.object)  # the servos take its weight from here on
            arm.move_to(self.lifted, self.rot, speed=0.2)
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


@dataclass(frozen=True)
class DropTarget:
    """Where a held object goes in the box: ``footprint`` (centre xy, half extents xy, top z when it lies
    there), the grip-site position of the ``release`` and the gripper ``yaw`` there."""

    footprint: tuple[np.ndarray, np.ndarray, float]
    release: np.ndarray
    yaw: float


Footprint = tuple[np.ndarray, np.ndarray, float]


def drop_targets(robot: Robot, grip: Grasp, gripper_yaw: float, count: int = DROP_CANDIDATES,
                 taken: typing.Sequence[Footprint] = (), hand: str | None = None) -> list[DropTarget]:
    """The best places to release a held object in the box, best first, at least :data:`SPOT_SPREAD` apart,
    none overlapping the footprints ``taken`` (promised to another drop: nothing lies there yet to put this
    one on, and that drop will need the room).

    The gripper turns by the least angle that aligns the object with the box's walls. A place is a point
    of a grid of :data:`SPOT_STEP` inside the walls (keeping :data:`SPOT_MARGIN` from them); lower is
    better (the box bottom while there is room, else the lowest of what was dropped before), then nearer
    to the box's corner closest to the shoulder of ``hand`` (None: to the robot), so that the box fills
    from the corner the arm reaches best.
    """
    box, table = robot.world.scene.box, robot.world.scene.table
    centre = np.asarray(box.centre)
    half = np.array(grip.size[:2]) / 2
    yaw = gripper_yaw
    if grip.shape != "cylinder":
        options = []
        for k in range(4):  # object yaw k * 90 deg; the gripper is symmetric, so half turns are free
            g = k * math.pi / 2 - grip.yaw_offset
            turn = (g - gripper_yaw + math.pi / 2) % math.pi - math.pi / 2
            options.append((abs(turn), k % 2, gripper_yaw + turn))
        _, odd, yaw = min(options)
        half = half[::-1] if odd else half
    room = np.maximum(np.asarray(box.inner_size) / 2 - half - SPOT_MARGIN, 0.0)
    corners = [centre + np.array([sx, sy]) * room for sx in (-1, 1) for sy in (-1, 1)]
    base = np.asarray(robot.world.scene.robot.base) if hand is None else robot.data.xpos[robot.world.body(hand[0] + "_shoulder")][:2]
    corner = min(corners, key=lambda c: float(np.linalg.norm(c - base)))
    axes = [np.linspace(-r, r, max(1, int(2 * r / SPOT_STEP) + 1)) for r in room]
    floor0 = table.height + box.wall
    ranked = []
    for dx in axes[0]:
        for dy in axes[1]:
            c = centre + [dx, dy]
            if any(np.all(np.abs(c - tc) < half + SPOT_GAP / 2 + th) for tc, th, _ in taken):
                continue
            under = [(top, np.prod(np.clip(np.minimum(pc + ph, c + half) - np.maximum(pc - ph, c - half), 0, None)))
                     for pc, ph, top in robot.placed]
            under = [(top, area) for top, area in under if area > 0]
            floor = max((top for top, _ in under), default=floor0)
            if under and sum(a for t, a in under if t > floor - PILE_LEVEL) < MIN_SUPPORT * np.prod(2 * half):
                continue  # it would lie on an edge and tip over
            ranked.append(((round(floor, 2), float(np.linalg.norm(c - corner))), c, floor))
    ranked.sort(key=lambda r: r[0])
    # the palm, long across the grip, reaches over what lies in the box beside the spot: it must clear it
    tops = [((pc[0], pc[1]), (2 * ph[0], 2 * ph[1]), 0.0, top) for pc, ph, top in robot.placed]
    rim_release = table.height + box.height + RIM_CLEARANCE - grasping.PALM_ABOVE_SITE
    targets: list[DropTarget] = []
    for _, spot, floor in ranked:
        if any(np.linalg.norm(spot - t.release[:2]) < SPOT_SPREAD for t in targets):
            continue
        palm = grasping.palm_rectangle(spot, yaw)
        beside = max((top for c, sz, r, top in tops if rects_overlap(palm, (c, sz, r))), default=-math.inf)
        # the fingers go down into the box as far as the palm clears the rim and what lies beside the spot,
        # and no further than the pile under it
        release_z = max(floor + RELEASE_GAP + grip.depth, rim_release)
        palm_z = beside + RIM_CLEARANCE - grasping.PALM_ABOVE_SITE
        if palm_z > release_z + MAX_EXTRA_FALL:
            continue  # released that high above the pile it would fall too far and might tip over
        release_z = max(release_z, palm_z)
        targets.append(DropTarget((spot, half + SPOT_GAP / 2, release_z - grip.depth + grip.height), np.array([spot[0], spot[1], release_z]), float(yaw)))
        if len(targets) == count:
            break
    return targets


def plan_drop(robot: Robot, hand: str, q0: np.ndarray, start: np.ndarray, grip: Grasp, gripper_yaw: float,
              taken: typing.Sequence[Footprint] = (), tried: typing.Sequence[np.ndarray] = ()):
    """The first of :func:`drop_targets` (none on ``taken``) that the arm reaches from posture ``q0``
    (grip site at ``start``), not within :data:`SPOT_SPREAD` of a release position ``tried`` before, with
    its via-points and the reach; None when it reaches none."""
    arm = robot.arms[hand]
    for target in drop_targets(robot, grip, gripper_yaw, taken=taken, hand=hand):
        if any(np.linalg.norm(target.release[:2] - t[:2]) < SPOT_SPREAD for t in tried):
            continue
        path = carry_path(robot, start, target.release, grip.depth, grip.object)
        answer = reach(robot.model, arm.scratch, arm.arm, [(p, top_down(target.yaw)) for p in path], q0)
        if answer.reachable:
            return target, path, answer
    return None


class Drop(Skill):
    """Carry a held object over the box, release it and retreat to the ready pose.

    Args:
        robot: the robot.
        name: the object; it must be held (by ``hand`` when given).
        hand: the holding hand, or None to use whichever holds ``name``.
        taken: footprints in the box promised to another drop (the other arm's), not to be used.

    The carry goes through via-points above what lies between the object and the box. A carry that stalls
    short of its place aims again, from where the arm is, at the best place not tried yet (up to
    :data:`REAIMS` times). When the drop fails with the object still held (``unreachable``, ``timeout``),
    the skill first puts it back where it was lifted from and opens the hand, then fails with that first
    cause: the arm is free.

    Once started it knows ``footprint`` (where in the box it puts the object), ``path`` (via-points) and
    ``release``.
    """

    timeout = DROP_TIMEOUT

    def __init__(self, robot: Robot, name: str, hand: str | None = None, taken: typing.Sequence[Footprint] = ()):
        super().__init__(robot, name, hand)
        self.taken, self.tried = list(taken), []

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
        planned = plan_drop(self.robot, self.hand, arm.q, pos, self.grip, math.atan2(-rot[0, 1], rot[1, 1]), self.taken, self.tried)
        if planned is None:
            return False
        target, self.path, _ = planned
        self.tried.append(target.release)
        self.footprint, self.release, self.yaw = target.footprint, target.release, target.yaw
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
        self.robot.arms[self.hand].set_opening(self.grip.width + RELEASE_OPENING)  # not against the box walls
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
        self.robot.send_home(self.hand, carry_path(self.robot, pos, park, grasping.PAD_TIP_BELOW_SITE, ""), rot)
        if self.cause:
            self._fail(self.cause)
            return
        bottom = self.release[2] - self.grip.depth
        released = (np.array([*self.release[:2], bottom + self.grip.height / 2]), self.yaw + self.grip.yaw_offset, np.array(self.grip.size), self.grip.shape)
        if not self.robot.in_box(self.object, released):
            self._fail(MISSED_BOX)
            return
        self.robot.dropped.append(self.object)
        self.robot.placed.append(self.footprint)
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
        path = carry_path(self.robot, pos, back, self.grip.depth, self.object)
        if not self._reachable(*[(p, self.rot) for p in path]):
            # cannot put it back: straight down onto the table where it is, or released where it is
            table = self.robot.world.scene.table.height
            down = np.array([pos[0], pos[1], table + self.grip.depth + PUT_DOWN_CLEARANCE])
            path = [down] if self._reachable((down, self.rot)) else [pos]
        self._go("put back", path, "lower", last_speed=SPEED_LOWER)

    def _in_total(self) -> float:
        return self.robot.time - (self.started if self.started is not None else self.robot.time)


def run(robot: Robot, skill: Skill, max_time: float = 30.0) -> Status:
    """Step ``skill`` and the robot until it ends (for scripts and tests; behaviour trees step it themselves)."""
    end = robot.time + max_time
    while skill.step() is Status.RUNNING and robot.time < end:
        robot.tick()
    return skill.status
