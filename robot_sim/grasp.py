"""The grasp envelope and top-down grasp poses taken from an object's geometry.

The gripper closes two 12 mm pads, 8 cm tall, by friction; the palm sits 6 cm above the grip site and
the pad tips 2 cm below it. So a grasp puts the pads as low on the object as the palm allows (the palm
just above the top of a tall object), and never with the pad tips closer than :data:`TIP_CLEARANCE` to the
support: the highest of the object's bottom and whatever lies under the pads (the table, the object it
stands on, a neighbour). Pads pressed onto a support stick to it by friction and do not close.

Envelope: upright boxes and cylinders from :data:`MIN_HEIGHT` to 25 cm tall, no wider across the grip than
the opening allows (:data:`MAX_GRIP_WIDTH`), up to :data:`MAX_PAYLOAD`. :func:`envelope` names what is
outside it, before any arm moves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot_sim import reasons
from robot_sim.arm import MAX_OPENING
from robot_sim.control import top_down

#: Finger-pad tips reach this far (m) below the grip site; the palm's underside is this far above it.
PAD_TIP_BELOW_SITE = 0.02
PALM_ABOVE_SITE = 0.06
#: Clearance (m) between the pad tips and the support under them when grasping: tips pressed onto the
#: table or the object below stick there by friction and the fingers stall half closed (``slipped``).
TIP_CLEARANCE = 0.003
#: Clearance (m) between the palm and the top of the object.
PALM_CLEARANCE = 0.005
#: The palm's extent (m) along the closing direction and across it (assets/robot.xml), with 1 cm to spare.
PALM_LENGTH, PALM_WIDTH = 0.27, 0.07
#: Opening (m) beyond the object's width while approaching.
OPEN_MARGIN = 0.05
#: Widest object (m) across the grip: the open gripper must pass around it with the margin.
MAX_GRIP_WIDTH = MAX_OPENING - OPEN_MARGIN
#: Thinnest object (m) the pads can grip above its support.
MIN_HEIGHT = 0.0095
#: Heaviest object (kg) the friction grasp and the arm's servos hold.
MAX_PAYLOAD = 3.0
#: The approach starts this far (m) above the grasp, and the pad tips at least :data:`APPROACH_CLEARANCE`
#: above the object's top.
APPROACH_HEIGHT = 0.10
APPROACH_CLEARANCE = 0.025
#: The lift raises the grasp by at least this much (m), and the object's bottom at least
#: :data:`LIFT_CLEARANCE` above ``clear_z``; the carry that follows rises as high as its way needs.
LIFT_HEIGHT = 0.05
LIFT_CLEARANCE = 0.03


@dataclass(frozen=True)
class GraspPlan:
    """Grip-site poses of one top-down grasp, all with orientation ``rot``.

    Attributes:
        pregrasp: above the object, fingers open; grasp: where the fingers close; lifted: after the lift.
        rot: gripper orientation (pointing down, closing along the grip direction).
        yaw: the gripper's yaw in ``rot`` (rad).
        width: the width the fingers close on (m).
        depth: how far (m) the grip site sits above the object's bottom.
        height: the object's height (m).
    """

    pregrasp: np.ndarray
    grasp: np.ndarray
    lifted: np.ndarray
    rot: np.ndarray
    yaw: float
    width: float
    depth: float
    height: float

    def poses(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The poses in the order the arm takes them."""
        return [(self.pregrasp, self.rot), (self.grasp, self.rot), (self.lifted, self.rot)]


#: Directions (evenly spread over a half turn) the fingers may close along on a cylinder.
CYLINDER_DIRECTIONS = 6


def grip_directions(size: np.ndarray, yaw: float, shape: str = "box") -> list[tuple[float, float]]:
    """The directions the fingers may close along, with the width they close on: across a box's y side
    and its x side, those that fit the gripper, y first (none: ``too wide``); across a cylinder, any of
    :data:`CYLINDER_DIRECTIONS` directions, ``yaw``'s first."""
    if shape == "cylinder":
        if size[0] > MAX_GRIP_WIDTH + 1e-9:
            return []
        return [((yaw + k * math.pi / CYLINDER_DIRECTIONS + math.pi / 2) % math.pi - math.pi / 2, float(size[0]))
                for k in range(CYLINDER_DIRECTIONS)]
    return [
        ((yaw + extra + math.pi / 2) % math.pi - math.pi / 2, float(width))  # the gripper is symmetric
        for extra, width in ((0.0, size[1]), (math.pi / 2, size[0]))
        if width <= MAX_GRIP_WIDTH + 1e-9
    ]


def palm_rectangle(position: np.ndarray, grip_yaw: float) -> tuple[tuple[float, float], tuple[float, float], float]:
    """The palm's footprint over a grasp at ``position`` closing along ``grip_yaw``: ``((x, y), (sx, sy), yaw)``."""
    return (float(position[0]), float(position[1])), (PALM_WIDTH, PALM_LENGTH), grip_yaw  # long across grip_yaw


def envelope(size: np.ndarray, mass: float, shape: str = "box") -> str:
    """The reason an object is outside the grasp envelope (``too heavy``, ``too wide``, ``too thin``), or ''."""
    if mass > MAX_PAYLOAD:
        return reasons.TOO_HEAVY
    if not grip_directions(size, 0.0, shape):
        return reasons.TOO_WIDE
    if size[2] < MIN_HEIGHT:
        return reasons.TOO_THIN
    return ""


def grasp_height(centre_z: float, height: float, support_z: float = -math.inf) -> float:
    """Grip-site height of a grasp of an object ``height`` tall centred at ``centre_z``: as low as the pad
    tips (above the object's bottom and the ``support_z`` under the pads) and the palm (above the top)
    allow, so that the pads cover most of it."""
    bottom, top = max(centre_z - height / 2, support_z), centre_z + height / 2
    return max(bottom + PAD_TIP_BELOW_SITE + TIP_CLEARANCE, top - PALM_ABOVE_SITE + PALM_CLEARANCE)


#: The finger pads' thickness along the closing direction and their width across it (m, assets/robot.xml),
#: with a few millimetres to spare.
PAD_THICKNESS, PAD_WIDTH = 0.016, 0.036


def pad_rectangles(position: np.ndarray, grip_yaw: float, opening: float) -> list[tuple[tuple[float, float], tuple[float, float], float]]:
    """The footprints of the two open finger pads, ``opening`` apart around ``position``, closing along
    ``grip_yaw`` (:func:`robot_sim.control.top_down`: along the yawed y axis): ``((x, y), (sx, sy), yaw)``
    each, as :func:`palm_rectangle`."""
    d = opening / 2 + PAD_THICKNESS / 2
    c, s = math.cos(grip_yaw), math.sin(grip_yaw)
    return [((float(position[0] - k * d * s), float(position[1] + k * d * c)), (PAD_WIDTH, PAD_THICKNESS), grip_yaw)
            for k in (-1, 1)]


def plan(position: np.ndarray, size: np.ndarray, yaw: float, clear_z: float = -math.inf, direction: int = 0,
         shape: str = "box", support_z: float = -math.inf) -> GraspPlan | None:
    """The top-down grasp of an object (centre ``position``, full extents ``size``, ``yaw``, ``shape``),
    lifting its bottom above ``clear_z``, closing along the ``direction``-th of :func:`grip_directions`,
    the pad tips clear of ``support_z`` (the highest top under the pads); None when there is no such
    direction (too wide)."""
    directions = grip_directions(size, yaw, shape)
    if direction >= len(directions):
        return None
    grip_yaw, width = directions[direction]
    height = float(size[2])
    z = grasp_height(float(position[2]), height, support_z)
    bottom, top = position[2] - height / 2, position[2] + height / 2
    depth = z - bottom
    grasp = np.array([position[0], position[1], z])
    pre_z = max(z + APPROACH_HEIGHT, top + PAD_TIP_BELOW_SITE + APPROACH_CLEARANCE)
    lift_z = max(z + LIFT_HEIGHT, clear_z + LIFT_CLEARANCE + depth)
    return GraspPlan(
        pregrasp=np.array([grasp[0], grasp[1], pre_z]),
        grasp=grasp,
        lifted=np.array([grasp[0], grasp[1], lift_z]),
        rot=top_down(grip_yaw),
        yaw=grip_yaw,
        width=width,
        depth=float(depth),
        height=height,
    )
