"""Skills as non-blocking state machines: the :class:`Skill` machinery, ``locate`` and ``lift``
(``place`` at a pose: :mod:`robot_sim.place`).

The caller owns the clock: it calls :meth:`Skill.step` once per control tick (the skill decides and sets the
arm's targets) and then :meth:`robot_sim.robot.Robot.tick` (IK, servos, physics). A skill ends in SUCCESS or in
FAILURE with a reason from the one vocabulary of :mod:`robot_sim.reasons`.

A skill knows an object's pose only from what the head camera sees (:meth:`Robot.look`); it learns what it
holds and what lies on top from contacts. A skill that cannot see its object keeps looking for
:data:`LOOK_TIME` simulated seconds before it fails ``not visible``, as a real robot would look for a
moment before giving up (so that retries are spread in simulated time, not stacked on one instant).
Grasp poses come from the object's geometry (:mod:`robot_sim.grasp`); every move is checked with the same
IK reachability as arm choice (:mod:`robot_sim.reach`) before the arm moves; moves that carry the hand over
what lies on the way go through the via-points of :mod:`robot_sim.carry`.
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from robot_sim import grasp as grasping
from robot_sim import ik
from robot_sim.carry import Pose, carry_path, fixture_top_under, straight_height, turn_above_rise
from robot_sim.perception import Observation
from robot_sim.reach import Reach, reach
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
    beside,
    blocked,
)
from robot_sim.robot import Grasp, Robot

#: Opening (m) beyond the object's width while approaching.
OPEN_MARGIN = grasping.OPEN_MARGIN
APPROACH_HEIGHT = grasping.APPROACH_HEIGHT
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
#: Simulated seconds a skill keeps looking for an object it cannot see before it fails ``not visible``.
LOOK_TIME = 0.5
#: The whole skill fails with ``timeout`` after this many simulated seconds.
LIFT_TIMEOUT = 10.0
#: A move whose reference has ended but whose arm stays short of it this long (s) fails ``unreachable``,
#: unless its IK is stuck (residual above :data:`STUCK_RESIDUAL`, m and rad), when it goes on in joint space
#: (up to :data:`RESEEDS` times per skill: :meth:`Skill._reseed`).
STALL_TIME = 0.6
STUCK_RESIDUAL = 0.02
RESEEDS = 2
#: Speeds (m/s) of the carry and of the last, lowering move before a release.
SPEED_CARRY, SPEED_LOWER = 0.35, 0.15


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
        self._reseeds = 0
        self._route: list[tuple[np.ndarray, np.ndarray, float, tuple[float, float]]] = []  # via-points still to go
        self._then = ""

    @property
    def doing(self) -> str:
        """What it does now, for a behaviour's feedback: its phase."""
        return self.phase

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
        elif self.robot.time - self._stalled_since >= STALL_TIME and not self._reseed():
            self._halt(UNREACHABLE)
        return False

    def _reseed(self) -> bool:
        """Go on in joint space when the differential IK is stuck in a local minimum short of the move's end
        (its residual stays above :data:`STUCK_RESIDUAL`: no contact holds the arm back, the IK does): to the
        posture that the IK finds from the ready posture, as the reachability check did (:func:`reach`
        starts again from there too). At most :data:`RESEEDS` times per skill; False when it does not."""
        arm = self.robot.arms[self.hand]
        if self._reseeds >= RESEEDS or arm.residual < STUCK_RESIDUAL:
            return False
        pos, rot = arm.target_pose()
        found = ik.solve(self.robot.model, arm.scratch, arm.arm, arm.arm.rest, pos, rot)
        if not found.converged():
            return False
        self._reseeds += 1
        self._stalled_since = None
        arm.move_through_postures([found.q])
        return True

    def _go(self, phase: str, path: list[Pose], then: str, last_speed: float | None = None, last_z_tolerance: float = ARRIVED_Z) -> None:
        """Move through the via-points ``path`` (position and rotation each), shown as ``phase``; on arrival
        at the last one, enter phase ``then``. ``last_speed`` slows the last move (a descent) and
        ``last_z_tolerance`` says how close in height it has to end (a grasp of a thin object: closer).

        The via-points before the last one count as reached within :data:`VIA_TOLERANCE`: they only have to
        keep the hand above what lies below."""
        n = len(path)
        self._route = [
            (np.asarray(p, float), r, SPEED_CARRY if i < n - 1 or last_speed is None else last_speed,
             (VIA_TOLERANCE, VIA_TOLERANCE) if i < n - 1 else (ARRIVED, last_z_tolerance))
            for i, (p, r) in enumerate(path)
        ]
        self._then = then
        self._enter(phase)
        pos, rot, speed, _ = self._route[0]
        self.robot.arms[self.hand].move_to(pos, rot, speed=speed)

    def _follow(self) -> None:
        if not self._moving_ok():
            self._route = []
            return
        if self._arrived(*self._route[0][3]):
            self._route.pop(0)
            if self._route:
                pos, rot, speed, _ = self._route[0]
                self.robot.arms[self.hand].move_to(pos, rot, speed=speed)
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
    object's y side first; where the palm lies over something higher than its underside, the grasp is raised
    until the palm clears it (the pads grip higher up, or too little: :func:`fixture_in_the_way`)."""
    options = []
    for k, (grip_yaw, width) in enumerate(grasping.grip_directions(obs.size, obs.yaw, obs.shape)):
        pads = grasping.pad_rectangles(obs.position, grip_yaw, width + OPEN_MARGIN)
        support = max(max(robot.top_under(r, exclude=obs.name), fixture_top_under(robot, r)) for r in pads)
        plan = grasping.plan(obs.position, obs.size, obs.yaw, direction=k, shape=obs.shape, support_z=support)
        palm_bottom = plan.grasp[2] + grasping.PALM_ABOVE_SITE
        palm = grasping.palm_rectangle(plan.grasp, plan.yaw)
        under = max(robot.top_under(palm, exclude=obs.name), fixture_top_under(robot, palm))
        raised = max(0.0, support - (obs.position[2] - obs.size[2] / 2))  # of the object's height the pads miss
        above = under + grasping.PALM_CLEARANCE - palm_bottom
        if under > robot.world.scene.table.height and above > 0:
            plan = _raised(plan, above)  # the palm clears what lies under it; the pads grip higher up
        options.append((max(0.0, under - palm_bottom) + raised, k, plan))
    assert options, "checked by grasping.envelope"
    return min(options, key=lambda o: (o[0], o[1]))[2]


def approach_path(robot: Robot, start: np.ndarray, start_rot: np.ndarray, plan: grasping.GraspPlan, obs: Observation) -> list[Pose]:
    """The via-points of a lift's approach from grip-site position ``start`` (the hand at ``start_rot``) to
    ``plan``'s grasp of the object seen as ``obs``: over what lies on the way
    (:func:`robot_sim.carry.carry_path`, turning above the rise) to above the object, then down onto it.

    A hand that climbs on its way comes to the height it has over the object before any of it is over the
    object (:func:`approach_radius` away): climbing across it, the open fingers would strike its top edge
    and knock a tall object over."""
    path = [np.asarray(start, float), *carry_path(robot, start, plan.pregrasp, grasping.PAD_TIP_BELOW_SITE, obs.name)]
    over = next(i for i, p in enumerate(path) if np.allclose(p[:2], plan.pregrasp[:2]))  # the first point above it
    before, above = path[over - 1], path[over]
    if over > 0 and before[2] < above[2] - 1e-3:
        away = before[:2] - above[:2]
        distance, radius = float(np.linalg.norm(away)), approach_radius(obs)
        point = above[:2] + away * min(1.0, radius / distance) if distance > 1e-9 else above[:2]
        path.insert(over, np.array([point[0], point[1], above[2]]))
    return turn_above_rise(robot, start, start_rot, path[1:] + [plan.grasp], plan.rot, grasping.PAD_TIP_BELOW_SITE)


@dataclasses.dataclass(frozen=True)
class LiftPath:
    """The via-points of a lift (approach, grasp, lift: position and rotation each), their reach, and whether
    they go by way of the ready posture first (:func:`lift_path`)."""

    poses: list[Pose]
    reach: Reach
    detour: bool = False


def lift_path(robot: Robot, side: str, plan: grasping.GraspPlan, obs: Observation, q0: np.ndarray | None = None) -> LiftPath | None:
    """The lift by ``side`` with grasp ``plan`` of the object seen as ``obs``, from posture ``q0`` (default:
    the commanded one): the approach (:func:`approach_path`), the grasp and the lift; None when the IK does
    not reach them.

    An arm left beside the torso (parked, or sent out of the other arm's way) may find no posture for the
    first via-points from where it is, though it reaches the object: then it goes by way of its ready
    posture's grip-site position first, in a straight line, raised as high as that line needs to clear what
    lies near it (:func:`robot_sim.carry.straight_height`), and on from there."""
    arm = robot.arms[side]
    q = arm.q if q0 is None else q0
    start, rot = arm.pose_of(q)
    path = approach_path(robot, start, rot, plan, obs) + [(plan.lifted, plan.rot)]
    answer = reach(robot.model, arm.scratch, arm.arm, path, q)
    if answer.reachable:
        return LiftPath(path, answer)
    ready, ready_rot = arm.pose_of(arm.arm.rest)
    ready[2] = straight_height(robot, start, ready, grasping.PAD_TIP_BELOW_SITE, "")  # the object too is on the way
    path = [(ready, ready_rot)] + approach_path(robot, ready, ready_rot, plan, obs) + [(plan.lifted, plan.rot)]
    answer = reach(robot.model, arm.scratch, arm.arm, path, q)
    return LiftPath(path, answer, detour=True) if answer.reachable else None


def held_grasp(obs: Observation, plan: grasping.GraspPlan) -> Grasp:
    """What the hand will hold once grasp ``plan`` of the object seen as ``obs`` has lifted it."""
    return Grasp(obs.name, plan.depth, plan.height, plan.grasp.copy(), tuple(float(v) for v in obs.size), obs.shape,
                 float(obs.yaw - plan.yaw), plan.width)


def approach_radius(obs: Observation) -> float:
    """How far (m) from the centre of the object seen as ``obs`` the open hand may reach over it: half its
    diagonal and half the palm's length."""
    return float(np.hypot(obs.size[0], obs.size[1]) / 2 + grasping.PALM_LENGTH / 2)


def _raised(plan: grasping.GraspPlan, dz: float) -> grasping.GraspPlan:
    """``plan`` with the grasp, the approach above it and the lift ``dz`` higher."""
    up = np.array([0.0, 0.0, dz])
    return dataclasses.replace(plan, grasp=plan.grasp + up, pregrasp=plan.pregrasp + up, lifted=plan.lifted + up,
                               depth=plan.depth + dz)


#: The least height (m) of an object the pads must cover for a grasp to hold.
MIN_GRIP = 0.01


def gripped_height(obs: Observation, grasp_z: float) -> float:
    """How much (m) of the object seen as ``obs`` the pads' height covers with the grip site at ``grasp_z``."""
    return float(obs.position[2] + obs.size[2] / 2) - (grasp_z - grasping.PAD_TIP_BELOW_SITE)


def hand_rectangles(plan: grasping.GraspPlan) -> tuple[tuple, list[tuple]]:
    """The footprints of the palm and of the two open pads of grasp ``plan``."""
    return (grasping.palm_rectangle(plan.grasp, plan.yaw),
            grasping.pad_rectangles(plan.grasp, plan.yaw, plan.width + OPEN_MARGIN))


def fixture_in_the_way(robot: Robot, obs: Observation, plan: grasping.GraspPlan) -> bool:
    """Whether the fixture (a container's walls) leaves the hand of grasp ``plan`` of the object seen as
    ``obs`` no way to grip it: with the palm's underside clear of the fixture's top where the palm lies over
    it, and the open pads' tips clear of it where they do, the pads would cover less than :data:`MIN_GRIP`
    of the object. Unlike a neighbour, the fixture never moves away: such a grasp is not possible at all."""
    palm, pads = hand_rectangles(plan)
    table = robot.world.scene.table.height
    z = -np.inf
    palm_top = fixture_top_under(robot, palm)
    if palm_top > table:
        z = palm_top + grasping.PALM_CLEARANCE - grasping.PALM_ABOVE_SITE
    pads_top = max(fixture_top_under(robot, r) for r in pads)
    if pads_top > table:
        z = max(z, pads_top + grasping.PAD_TIP_BELOW_SITE + grasping.TIP_CLEARANCE)
    return gripped_height(obs, z) < MIN_GRIP


def held_off_by(robot: Robot, obs: Observation, plan: grasping.GraspPlan) -> str:
    """Why grasp ``plan`` (:func:`plan_lift`) cannot grip the object seen as ``obs`` ('' when it can): the
    palm, raised clear of what lies under it, leaves the pads less than :data:`MIN_GRIP` of the object (of a
    thin object, less than half its height: its own grasp covers no more). A neighbour that holds the hand up
    may be cleared away first (``blocked: X beside``, a wait); the fixture never moves (``unreachable``)."""
    if gripped_height(obs, plan.grasp[2]) >= min(MIN_GRIP, float(obs.size[2]) / 2):
        return ""
    palm, pads = hand_rectangles(plan)
    rects = [palm, *pads]
    z, name = max((robot.highest_under(r, exclude=obs.name) for r in rects), key=lambda t: t[0])
    if name is not None and z > max(fixture_top_under(robot, r) for r in rects):
        return beside(name)
    return UNREACHABLE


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
        outside = grasping.envelope(obs.size, self.robot.mass_of(self.object), obs.shape)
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
        held_off = held_off_by(self.robot, obs, self.plan)
        if held_off:
            self._fail(held_off)
            return
        self.rot, self.width = self.plan.rot, self.plan.width
        self.grasp_pos, self.pregrasp, self.lifted = self.plan.grasp, self.plan.pregrasp, self.plan.lifted
        self.grip = held_grasp(obs, self.plan)
        for hand in hands:
            self.hand = hand
            planned = lift_path(self.robot, hand, self.plan, obs)
            if planned is not None:
                break
        else:
            self._fail(UNREACHABLE)
            return
        self.robot.arms[self.hand].set_opening(self.width + OPEN_MARGIN)
        self._go("approach", planned.poses[:-1], "grip", last_speed=SPEED_LOWER, last_z_tolerance=GRASP_Z_TOLERANCE)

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


def run(robot: Robot, skill: Skill, max_time: float = 30.0) -> Status:
    """Step ``skill`` and the robot until it ends (for scripts and tests; behaviour trees step it themselves)."""
    end = robot.time + max_time
    while skill.step() is Status.RUNNING and robot.time < end:
        robot.tick()
    return skill.status
