"""Reachability: whether an arm's IK reaches a sequence of grip-site poses, and how comfortably.

Arm choice (which arm does a subtask), the skills' checks before they move and the random scene generator
all ask the same question through :func:`reach`, so that they agree: an arm that reaches the poses here is
an arm a skill will move.
"""

from __future__ import annotations

import functools
import typing
from dataclasses import dataclass

import mujoco
import numpy as np

from robot_sim import ik
from robot_sim.arm import SIDES, ArmIndex, arm_index
from robot_sim.geometry import Rect, rects_overlap

Pose = tuple[np.ndarray, np.ndarray]
#: Joint-limit margin (rad) below which the cost grows: a posture near a limit leaves no room to correct.
LIMIT_MARGIN = 0.3
#: Weight of the joint-limit term against the joint travel (rad) in the cost.
LIMIT_WEIGHT = 2.0
#: What stands under a parked hand keeps this far (m) below the hand's lowest point, within this margin (m)
#: round the hand's outline: the hand comes down there on its way home.
PARK_CLEARANCE, PARK_MARGIN = 0.01, 0.03


@dataclass(frozen=True)
class Reach:
    """The answer of :func:`reach` for one arm.

    Attributes:
        side: the arm.
        reachable: every pose is reached within the IK tolerance, in turn.
        cost: joint travel (rad) from the start posture through every pose, plus a penalty for ending near a
            joint limit; infinite when not reachable.
        q: the posture at the last pose reached.
    """

    side: str
    reachable: bool
    cost: float
    q: np.ndarray


def reach(model: mujoco.MjModel, scratch: mujoco.MjData, arm: ArmIndex, poses: typing.Iterable[Pose], q0: np.ndarray | None = None) -> Reach:
    """Whether ``arm`` reaches every pose of ``poses`` in turn, starting from ``q0`` (default: its ready posture).

    A pose the IK does not reach from the posture of the pose before is tried again from the ready posture
    (the differential IK's local minima depend on where it starts)."""
    q = arm.rest if q0 is None else q0
    travel = 0.0
    for pos, rot in poses:
        result = ik.solve(model, scratch, arm, q, pos, rot)
        if not result.converged() and q is not arm.rest:  # a local minimum of the start: from the ready posture
            result = ik.solve(model, scratch, arm, arm.rest, pos, rot)
        if not result.converged():
            return Reach(arm.side, False, float("inf"), result.q)
        travel += float(np.linalg.norm(result.q - q))
        q = result.q
    margin = float(np.min(np.minimum(q - arm.lower, arm.upper - q)))
    return Reach(arm.side, True, travel + LIMIT_WEIGHT * max(0.0, LIMIT_MARGIN - margin) / LIMIT_MARGIN, q)


def parked_hand(model: mujoco.MjModel, scratch: mujoco.MjData, arm: ArmIndex) -> tuple[Rect, float]:
    """Where ``arm``'s hand (palm and fingers) is at its park posture: its outline on the table (``((x, y),
    (sx, sy), 0)``, the bounds of its geoms) and its lowest point (z); computed on ``scratch``."""
    ik.forward(model, scratch, arm, arm.park)
    hand = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, arm.side[0] + "_hand")
    bodies = [hand] + [b for b in arm.bodies if model.body_parentid[b] == hand]
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for g in np.flatnonzero(np.isin(model.geom_bodyid, bodies)):
        xmat = scratch.geom_xmat[g].reshape(3, 3)
        centre = scratch.geom_xpos[g] + xmat @ model.geom_aabb[g, :3]
        half = np.abs(xmat) @ model.geom_aabb[g, 3:]
        lo, hi = np.minimum(lo, centre - half), np.maximum(hi, centre + half)
    centre, size = (lo[:2] + hi[:2]) / 2, hi[:2] - lo[:2]
    return ((float(centre[0]), float(centre[1])), (float(size[0]), float(size[1])), 0.0), float(lo[2])


def under_parked_hand(parked: tuple[Rect, float], rect: Rect, top: float) -> bool:
    """Whether something with footprint ``rect`` and top ``top`` (z) stands in the way of the parked hand
    ``parked`` (:func:`parked_hand`), with :data:`PARK_CLEARANCE` below it and :data:`PARK_MARGIN` round it."""
    (centre, (sx, sy), yaw), low = parked
    return top > low - PARK_CLEARANCE and rects_overlap(rect, (centre, (sx + 2 * PARK_MARGIN, sy + 2 * PARK_MARGIN), yaw))


class ReachModel:
    """Reachability on a model of its own: the robot alone (no scene), standing at ``base``.

    For planning before a world exists (the scene generator); a robot in a world asks :func:`reach` on its
    own model.
    """

    def __init__(self, base: tuple[float, float] = (0.0, 0.0)):
        self.model = _robot_model(tuple(base))
        self.scratch = mujoco.MjData(self.model)
        self.arms = {side: arm_index(self.model, side) for side in SIDES}

    def reach(self, side: str, poses: typing.Iterable[Pose]) -> Reach:
        return reach(self.model, self.scratch, self.arms[side], poses)

    def sides(self, poses: typing.Sequence[Pose]) -> list[str]:
        """The arms that reach all of ``poses``, the cheaper first."""
        answers = [self.reach(side, poses) for side in SIDES]
        return [a.side for a in sorted(answers, key=lambda a: a.cost) if a.reachable]


@functools.lru_cache(maxsize=4)
def _robot_model(base: tuple[float, float]) -> mujoco.MjModel:
    from robot_sim.world import ROBOT_XML

    spec = mujoco.MjSpec.from_file(str(ROBOT_XML))
    spec.body("torso").pos = [base[0], base[1], 0.0]
    return spec.compile()
