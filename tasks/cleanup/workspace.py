"""Two arms at once, kept apart: each skill claims the space its arm will sweep before the arm moves.

Both arms move in one world: when two subtasks run at once (``run_mission(concurrent=True)``) or the
threads of a bimanual subtask run together, and one subtask at a time too, where the idle arm waits in its
park posture (or where its last move left it) and may hang in the way of the other. Before a skill moves its arm, it asks :class:`Workspaces` for the
postures it will pass through (the IK of its via-points, sampled every :data:`STEP` along each straight
move). The claim is granted when, at every one of them, the arm (links, palm, pads and the object it
holds) keeps :data:`CLEARANCE` from the other arm at everything that arm may do: its current posture, the
postures its running skill claimed, where it is commanded to go, and the drop its thread has still to do
(predicted when its lift was granted). Otherwise the skill waits, RUNNING, saying why.

A lift granted with its drop predicted also reserves the place in the box that drop aims at: the other
arm's drops keep off it (:meth:`Workspaces.taken`) until this arm's drop has ended, so that the place a
lift was granted for is still there when its drop starts.

Claims are first come, first served: an arm that starts a lift while the other carries an object checks
its lift against that carry and the carry's drop; the other arm's drop never waits for it. The one wait
that could last for ever, an arm blocked by the other one idling in its park posture (which, in the
default scene, hangs over the box), is resolved by moving the idle arm out of the way, to the first
:meth:`yield posture <Workspaces._yield>` clear of the claim (and, for a lift, of the drop that follows),
through exactly the postures checked; when none is clear, :meth:`Workspaces.stuck` says so and the skill
gives up with ``unreachable`` (arm choice then asks the other arm). Distances come from MuJoCo's
``mj_geomDistance`` on the robot's own geoms, whether or not the arm links collide in the physics.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import typing

import mujoco
import numpy as np

from robot_sim import grasp as grasping
from robot_sim import skills as sim_skills
from robot_sim.arm import SIDES, other_arm
from robot_sim.carry import clear_way
from robot_sim.control import top_down
from robot_sim.robot import Grasp, Robot
from robot_sim.place import PlaceTarget, plan_place
from tasks.cleanup.drop import DropTarget, Footprint, plan_drop

#: Least distance (m) between the two arms (and what they hold) at every claimed posture.
CLEARANCE = 0.04
#: Claimed postures are sampled this far apart (m) along each straight move of the grip site.
STEP = 0.05
#: An arm sent out of the way has arrived within this joint distance (rad) of its yield posture.
ARRIVED = 0.05
#: Simulated seconds an arm sent out of the way has to get there.
YIELD_TIME = 4.0
#: How many routes to yield postures are remembered (each a few kB) before they are forgotten at once.
YIELD_ROUTES_KEPT = 400
#: Joint-space samples between an arm's posture now and the first posture it is sent to.
BETWEEN = 4
#: Grip-site positions (relative to the arm's shoulder, y mirrored for the left arm) tried, in this order, as
#: yield postures, gripper down: out to the side of the torso, beyond the table's edge in the default scene;
#: then raised above the shoulder, for the other arm reaching across in front of this shoulder (the arm
#: hanging beside the torso would stay in its way; the head camera's rays leave the robot's own geoms out).
YIELD_OFFSETS = ((0.0, -0.5, -0.3), (0.1, -0.5, -0.2), (0.2, -0.5, -0.1), (0.0, -0.4, -0.3), (0.1, -0.4, -0.2), (0.2, -0.3, -0.1),
                 (0.3, -0.1, 0.3), (0.2, -0.3, 0.3), (0.1, -0.4, 0.2), (0.3, -0.1, 0.15))


@dataclasses.dataclass
class _Arm:
    """What one arm may do: the postures claimed by its skill (after it ended, the last one), its thread's
    pending drop (and the place in the box it reserves), and the whole route of its last granted claim."""

    claim: list[np.ndarray] = dataclasses.field(default_factory=list)
    pending: list[np.ndarray] = dataclasses.field(default_factory=list)
    route: list[np.ndarray] = dataclasses.field(default_factory=list)
    spot: Footprint | None = None
    busy: bool = False  # a skill of this arm runs
    yielding: bool = False  # sent out of the other arm's way while idle
    yield_since: float = 0.0


class Workspaces:
    """The claims of both arms of ``robot`` (see the module documentation).

    Args:
        robot: the robot whose arms it keeps apart.
        clearance: see :data:`CLEARANCE`.
    """

    def __init__(self, robot: Robot, clearance: float = CLEARANCE):
        self.robot, self.clearance = robot, clearance
        model = robot.model
        self.scratch = mujoco.MjData(model)
        self.geoms = {s: [g for g in range(model.ngeom) if model.geom_bodyid[g] in robot.world.arms[s].bodies] for s in SIDES}
        self.arms = {s: _Arm() for s in SIDES}
        self._stuck = {s: False for s in SIDES}
        self._yield_routes: dict[bytes, list[np.ndarray] | None] = {}

    # -- postures --------------------------------------------------------------------------------

    def route(self, side: str, poses: typing.Sequence[tuple[np.ndarray, np.ndarray]], q0: np.ndarray | None = None) -> list[np.ndarray] | None:
        """The postures of ``side`` along straight moves of its grip site through ``poses`` (position,
        rotation; sampled every :data:`STEP`), from ``q0`` (default: its commanded posture); None when the IK
        does not reach one."""
        arm = self.robot.arms[side]
        q = arm.q.copy() if q0 is None else q0
        pos = arm.pose_of(q)[0]
        out = [q]
        for end, rot in poses:
            n = max(1, math.ceil(float(np.linalg.norm(end - pos)) / STEP))
            for k in range(1, n + 1):
                answer = sim_skills.reach(self.robot.model, arm.scratch, arm.arm, [(pos + (end - pos) * k / n, rot)], q)
                if not answer.reachable:
                    if k == n:  # the skill's own check (the via-points) fails too: it will not move there
                        return None
                    continue  # a sample between via-points: the servo passes near it
                q = answer.q
                out.append(q)
            pos = np.asarray(end, float)
        return out

    def lift_route(self, side: str, obj: str) -> tuple[list[np.ndarray], np.ndarray, Grasp, float] | None:
        """The postures of a lift of ``obj`` by ``side`` as the skill will plan it, with the lifted grip-site
        position, the grasp and the gripper yaw; None when the lift will not move the arm (not visible,
        blocked, outside the envelope: the skill fails at once) or cannot reach."""
        robot = self.robot
        obs = robot.look(obj)
        if not obs.visible or robot.on_top_of(obj) or grasping.envelope(obs.size, robot.mass_of(obj), obs.shape):
            return None
        plan = sim_skills.plan_lift(robot, obs)
        planned = sim_skills.lift_path(robot, side, plan, obs)
        postures = self.route(side, planned.poses) if planned is not None else None
        if postures is None:
            return None
        grip = sim_skills.held_grasp(obs, plan)
        return postures, plan.lifted, grip, plan.yaw

    def drop_route(self, side: str, q0: np.ndarray, start: np.ndarray, grip: Grasp, yaw: float, relay: PlaceTarget | None = None
                   ) -> tuple[list[np.ndarray], Footprint | None] | None:
        """The postures of a drop from posture ``q0`` (grip site at ``start``): the carry to the first reachable
        place in the box not :meth:`taken` by the other arm (or to the ``relay`` of a hand-over), the retreat
        up and the way to the park posture; with the footprint of that place in the box (None at a relay)."""
        if relay is not None:
            planned = plan_place(self.robot, side, q0, start, grip, [relay])
        else:
            planned = plan_drop(self.robot, side, q0, start, grip, yaw, self.taken(side))
        if planned is None:
            return None
        target, path, _ = planned
        rot = top_down(target.yaw)
        up = target.release + [0, 0, sim_skills.APPROACH_HEIGHT]
        carry = self.route(side, [*path, (up, rot)], q0)
        if carry is None:
            return None
        park = self.robot.arms[side].arm.park
        return carry + [carry[-1] + (park - carry[-1]) * k / BETWEEN for k in range(1, BETWEEN + 1)], target.footprint if isinstance(target, DropTarget) else None

    def taken(self, side: str) -> list[Footprint]:
        """The place in the box that the other arm's pending drop reserved (none when it has none)."""
        spot = self.arms[other_arm(side)].spot
        return [spot] if spot is not None else []

    # -- claims ----------------------------------------------------------------------------------

    def request(self, side: str, postures: typing.Sequence[np.ndarray], pending: typing.Sequence[np.ndarray] = (),
                held: str | None = None, carry: bool = False, spot: Footprint | None = None) -> str | None:
        """Claim ``postures`` for a skill of ``side`` (and its thread's ``pending`` drop, aiming at ``spot`` in
        the box): None when granted, else why it waits. A lift keeps clear of the other arm's pending drop
        too; a ``carry`` (the drop of an object already held) does not: the other arm's drop, if it has one,
        waits for this one. An idle other arm in the way, of the skill or of the drop that follows a lift, is
        sent to a yield posture; when no yield posture clears the way, :meth:`stuck` says so (the idle arm
        will not move by itself: the skill cannot be done with this arm now). A carry keeps the spot its lift
        reserved until it ends."""
        other = other_arm(side)
        self._stuck[side] = False
        theirs = self._reserved(other, pending=not carry)
        apart = self._apart(side, list(postures), held, other, theirs)
        postures_and_drop = list(postures)
        if not carry and pending and self._idle(other):
            # the idle other arm stays where it waits (or is sent) through the drop that follows too: that
            # drop keeps clear of it, and an arm sent aside goes where it clears both, now or never
            postures_and_drop += pending
            apart = apart and self._apart(side, list(pending), None, other, theirs)
        if apart:
            if carry:
                spot = self.arms[side].spot
            self.arms[side] = _Arm(list(postures), list(pending), list(postures), spot=spot, busy=True)
            self.arms[other].yielding = False
            return None
        mover = self.arms[other]
        if mover.yielding and (np.linalg.norm(self._now(other) - mover.claim[-1]) < ARRIVED
                               or self.robot.time - mover.yield_since > YIELD_TIME):
            mover.yielding = False  # it is where it was sent (or stopped short), and still in the way: try again
        if mover.yielding:
            return f"waiting for the {other} arm to move out of the way"
        if self._idle(other):
            if self._yield(other, side, postures_and_drop):
                return f"waiting for the {other} arm to move out of the way"
            self._stuck[side] = True
        return f"waiting for the {other} arm"

    def stuck(self, side: str) -> bool:
        """Whether the last :meth:`request` of ``side`` waits for the other arm idling in the way with no
        yield posture clear of the claim: a wait that only ends when that arm gets work of its own."""
        return self._stuck[side]

    def ended(self, side: str) -> None:
        """The skill of ``side`` ended: its arm keeps only where it was last sent (and the pending drop while it
        holds an object)."""
        arm = self.arms[side]
        arm.busy = False
        arm.claim = arm.claim[-1:]
        if side not in self.robot.held:
            arm.pending, arm.spot = [], None

    def _now(self, side: str) -> np.ndarray:
        return self.robot.data.qpos[self.robot.arms[side].arm.qpos].copy()

    def _reserved(self, side: str, pending: bool = True) -> list[np.ndarray]:
        """Every posture ``side`` may take before it asks again: where it is, where it goes, what it claimed."""
        arm = self.robot.arms[side]
        now = self._now(side)
        claim = self.arms[side].claim
        first = claim[0] if claim else arm.q
        between = [now + (first - now) * k / BETWEEN for k in range(1, BETWEEN)]
        return [now, *between, arm.q.copy(), *claim, *(self.arms[side].pending if pending else ())]

    def _idle(self, side: str) -> bool:
        return not self.arms[side].busy and side not in self.robot.held

    def _yield(self, side: str, to: str, claim: list[np.ndarray]) -> bool:
        """Send idle ``side`` to the first yield posture clear of ``to``'s ``claim`` (on a way clear of ``to``,
        which waits where it is meanwhile); False when none is.

        The way goes over what lies under it (:func:`robot_sim.carry.clear_way`: an arm idling low beside a
        tall object after a drop turns only above it); only where no such way to any yield posture is clear
        of ``to`` (and reached), a straight one."""
        arm = self.robot.arms[side]
        shoulder = self.robot.data.xpos[self.robot.world.body(side[0] + "_shoulder")]
        mirror = np.array([1.0, 1.0 if side == "right" else -1.0, 1.0])
        pos, rot = arm.commanded_pose()
        for over, offset, yaw in itertools.product((True, False), YIELD_OFFSETS, (0.0, math.pi / 2)):
            target = shoulder + mirror * offset
            way = clear_way(self.robot, pos, rot, target, top_down(yaw), grasping.PAD_TIP_BELOW_SITE, "") if over \
                else [(target, top_down(yaw))]
            route = self._yield_route(side, way)
            if route is None or not self._apart(side, route[-1:], None, to, claim) \
                    or not self._apart(side, route, None, to, [self._now(to), self.robot.arms[to].q]):
                continue
            arm.move_through_postures(route[1:])  # the postures checked, not what the IK would find on its own
            self.arms[side].claim, self.arms[side].yielding = route[-1:], True
            self.arms[side].yield_since = self.robot.time
            return True
        return False

    def _yield_route(self, side: str, way: list[tuple[np.ndarray, np.ndarray]]) -> list[np.ndarray] | None:
        """:meth:`route` of ``way`` from the arm's commanded posture, remembered: a claim that waits asks for
        a yield every :data:`tasks.cleanup.skills.RECHECK`, mostly of an arm that has not moved, along the
        same ways."""
        key = np.concatenate([self.robot.arms[side].q, *(np.concatenate([p, r.ravel()]) for p, r in way)]).tobytes()
        if key not in self._yield_routes:
            if len(self._yield_routes) >= YIELD_ROUTES_KEPT:
                self._yield_routes.clear()
            self._yield_routes[key] = self.route(side, way)
        return self._yield_routes[key]

    # -- geometry --------------------------------------------------------------------------------

    def _apart(self, a: str, qa: list[np.ndarray], held_a: str | None, b: str, qb: list[np.ndarray]) -> bool:
        """Whether arm ``a`` at every posture of ``qa`` keeps the clearance from arm ``b`` at every one of ``qb``."""
        held_b = self.robot.held[b].object if b in self.robot.held else None
        model, d, reach = self.robot.model, self.scratch, self.clearance
        placed_b = self._placed(b, qb, held_b)
        for geoms_a, lo_a, hi_a in self._placed(a, qa, held_a):
            for geoms_b, lo_b, hi_b in placed_b:
                if np.any(lo_a - reach > hi_b) or np.any(lo_b - reach > hi_a):
                    continue  # their bounding boxes are apart
                for g1, p1, m1, r1 in geoms_a:
                    d.geom_xpos[g1], d.geom_xmat[g1] = p1, m1
                    for g2, p2, m2, r2 in geoms_b:
                        if math.dist(p1, p2) > r1 + r2 + reach:
                            continue
                        d.geom_xpos[g2], d.geom_xmat[g2] = p2, m2
                        if mujoco.mj_geomDistance(model, d, g1, g2, reach, None) < reach:
                            return False
        return True

    def _placed(self, side: str, postures: list[np.ndarray], held: str | None):
        """The arm's geoms (and the held object's, fixed to the hand) at each posture, as ((geom, pos, mat,
        bounding radius) each, lower and upper corner of their bounding box)."""
        model, data, d = self.robot.model, self.robot.data, self.scratch
        arm = self.robot.arms[side].arm
        rel = None
        if held is not None:
            g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, held)
            site_pos, site_mat = data.site_xpos[arm.site], data.site_xmat[arm.site].reshape(3, 3)
            rel = (g, site_mat.T @ (data.geom_xpos[g] - site_pos), site_mat.T @ data.geom_xmat[g].reshape(3, 3))
        out = []
        for q in postures:
            d.qpos[arm.qpos] = q
            mujoco.mj_kinematics(model, d)
            placed = [(g, d.geom_xpos[g].copy(), d.geom_xmat[g].copy(), float(model.geom_rbound[g])) for g in self.geoms[side]]
            if rel is not None:
                g, p, m = rel
                site_pos, site_mat = d.site_xpos[arm.site], d.site_xmat[arm.site].reshape(3, 3)
                placed.append((g, site_pos + site_mat @ p, (site_mat @ m).ravel(), float(model.geom_rbound[g])))
            pos = np.array([p for _, p, _, _ in placed])
            radius = np.array([[r] for *_, r in placed])
            out.append((placed, (pos - radius).min(0), (pos + radius).max(0)))
        return out
