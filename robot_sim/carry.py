"""Collision-clearing motion of the hand: via-points above what the camera sees near the way.

Task-neutral helpers of the skills (:mod:`robot_sim.skills`, :mod:`robot_sim.place`) and of whoever plans
for them (arm choice, workspace claims): how high a hand, with what hangs below its grip site, must pass
over the straight line between two points, and the via-points of such a carry. Besides the objects the camera
sees, the hand clears the scene's fixture on the table (the static outline and top that the scene
describes, :func:`fixture_outline`), everywhere along a carry.
"""

from __future__ import annotations

import numpy as np

from robot_sim import grasp as grasping
from robot_sim.geometry import rects_overlap
from robot_sim.robot import Robot

#: Horizontal distance (m) from the carry's straight line within which objects count as obstacles.
CARRY_CORRIDOR = 0.15
#: Points along a carry at which the obstacles under it are checked.
CARRY_SAMPLES = 6


def fixture_outline(robot: Robot) -> tuple[tuple, float]:
    """The scene's fixture on the table: its outline (``((x, y), (sx, sy), yaw)``) and its top (z)."""
    fixture, table = robot.world.scene.box, robot.world.scene.table
    return (fixture.centre, fixture.outer_size, 0.0), table.height + fixture.height


def fixture_top_under(robot: Robot, rect) -> float:
    """The fixture's top when ``rect`` overlaps its outline, the table's height otherwise."""
    outline, top = fixture_outline(robot)
    if rects_overlap(rect, outline):
        return top
    return robot.world.scene.table.height


def _obstacle_tops(robot: Robot, start: np.ndarray, end: np.ndarray, exclude: str) -> np.ndarray:
    """The highest top the camera sees near each of :data:`CARRY_SAMPLES` points from ``start`` to ``end``
    (and the fixture's top everywhere)."""
    _, rim = fixture_outline(robot)
    return np.array([max(rim, robot.obstacle_top(start + f * (end - start), exclude=exclude, radius=CARRY_CORRIDOR))
                     for f in np.linspace(0.0, 1.0, CARRY_SAMPLES)])


def clear_height(robot: Robot, start: np.ndarray, end: np.ndarray, depth: float, exclude: str) -> float:
    """The grip-site height at which what hangs ``depth`` below it clears everything the camera sees near
    the straight line from ``start`` to ``end`` (and the fixture), by :data:`robot_sim.grasp.LIFT_CLEARANCE`."""
    return float(_obstacle_tops(robot, start, end, exclude).max()) + grasping.LIFT_CLEARANCE + depth


def carry_path(robot: Robot, start: np.ndarray, end: np.ndarray, depth: float, exclude: str) -> list[np.ndarray]:
    """Via-points from ``start`` to ``end`` for what hangs ``depth`` below the grip site: up to
    :func:`clear_height` (when below it), across to above ``end`` (a straight line between two points at or
    above that height stays above it), then down to ``end``.

    When the straight line from ``start`` to above ``end`` already clears what lies under each point of it,
    the rise is left out: a hand that starts high (the park posture beside the torso) goes there directly
    instead of first climbing to where it may not reach."""
    tops = _obstacle_tops(robot, start, end, exclude) + grasping.LIFT_CLEARANCE + depth
    z = max(end[2], float(tops.max()))
    above_end = np.array([end[0], end[1], z])
    path = []
    if z > start[2] + 1e-3 and not _above(start[2], z, tops):
        path.append(np.array([start[0], start[1], z]))
    path.append(above_end)
    if z > end[2] + 1e-3:
        path.append(end.copy())
    return path


def rise_clear(robot: Robot, start: np.ndarray, depth: float) -> float:
    """The grip-site height at which what hangs ``depth`` below it clears, by
    :data:`robot_sim.grasp.LIFT_CLEARANCE`, what the camera sees within :data:`CARRY_CORRIDOR` of ``start``
    (and the fixture, when that near it)."""
    around = ((float(start[0]), float(start[1])), (2 * CARRY_CORRIDOR, 2 * CARRY_CORRIDOR), 0.0)
    top = max(robot.obstacle_top(start, radius=CARRY_CORRIDOR), fixture_top_under(robot, around))
    return top + grasping.LIFT_CLEARANCE + depth


def _above(z0: float, z1: float, tops: np.ndarray) -> bool:
    """Whether a straight line from height ``z0`` to ``z1`` stays above ``tops`` (at evenly spread samples)."""
    return bool(np.all(z0 + np.linspace(0.0, 1.0, len(tops)) * (z1 - z0) >= tops))


def straight_height(robot: Robot, start: np.ndarray, end: np.ndarray, depth: float, exclude: str) -> float:
    """The least grip-site height, at least ``end``'s, of a point above ``end`` that a straight line from
    ``start`` reaches with what hangs ``depth`` below the grip site clear of what lies near the way all
    along (:func:`clear_height`'s obstacles, by the same clearance)."""
    tops = _obstacle_tops(robot, start, end, exclude) + grasping.LIFT_CLEARANCE + depth
    f = np.linspace(0.0, 1.0, len(tops))[1:]
    return float(max(end[2], *(start[2] + (tops[1:] - start[2]) / f)))


#: A via-point of a move: grip-site position and the hand's rotation there.
Pose = tuple[np.ndarray, np.ndarray]


def turn_above_rise(robot: Robot, start: np.ndarray, start_rot: np.ndarray, path: list[np.ndarray], rot: np.ndarray,
                    depth: float) -> list[Pose]:
    """The via-points ``path`` from ``start`` with the hand's rotation at each: ``rot``, except on a first
    via-point straight above ``start`` (the rise of :func:`carry_path`) while what hangs ``depth`` below the
    hand is lower than what stands around it (:func:`rise_clear`): there the hand keeps ``start_rot``, as
    turning low, the long palm would sweep what stands beside it."""
    rises = len(path) > 1 and np.linalg.norm(np.asarray(path[0])[:2] - np.asarray(start)[:2]) < 1e-6 \
        and rise_clear(robot, start, depth) > start[2] + 1e-3
    return [(np.asarray(p, float), start_rot if i == 0 and rises else rot) for i, p in enumerate(path)]


def clear_way(robot: Robot, start: np.ndarray, start_rot: np.ndarray, end: np.ndarray, rot: np.ndarray, depth: float,
              exclude: str) -> list[Pose]:
    """The via-points of :func:`carry_path` from ``start`` (the hand at ``start_rot``) to ``end`` (at ``rot``),
    turning above the rise (:func:`turn_above_rise`)."""
    return turn_above_rise(robot, start, start_rot, carry_path(robot, start, end, depth, exclude), rot, depth)
