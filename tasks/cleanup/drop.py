"""Dropping into the clean-up box: the places in the box, the piles, and the ``drop`` skill.

The box is the clean-up task's fixture (:mod:`tasks.cleanup.arena`); choosing where in it an object goes is
the task's business, so it lives here, and the robot's task-neutral :class:`robot_sim.place.Place` does the
carry, the release, the re-aims and the recovery. :func:`drop_targets` ranks the places in the box
(those that leave room for what is still on the table first; lowest first, then the lesser turn of the
wrist, then nearest the corner the arm reaches best; keeping off footprints promised to another drop),
:func:`plan_drop` takes the first one the arm reaches, and :class:`Drop` is a ``Place`` whose
candidates are those places and which succeeds only when the object rests in the box
(:func:`tasks.cleanup.arena.in_box`), recording where it lies (``Robot.placed``: the piles that later drops
may go on).
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass

import numpy as np

from robot_sim import grasp as grasping
from robot_sim.geometry import rects_overlap
from robot_sim.place import RELEASE_OPENING, PlaceTarget, Place, plan_place
from robot_sim.reach import under_parked_hand
from robot_sim.reasons import MISSED_BOX
from robot_sim.robot import Grasp, Robot
from tasks.cleanup.arena import in_box

#: The palm clears the box rim by this much (m) at the release; the object's bottom is released at least
#: this far above the pile below it.
RIM_CLEARANCE = 0.01
RELEASE_GAP = 0.005
#: Grid step (m) of the drop spots in the box; the least gap between a dropped object and a wall, and
#: between dropped objects side by side.
SPOT_STEP = 0.01
SPOT_MARGIN = 0.025
SPOT_GAP = 0.02
#: The least gap (m) between a dropped object and a wall parallel to the closing direction: no pad goes
#: down between them, only the pad's edge where the object is narrower than the pad.
SPOT_MARGIN_ALONG = 0.01
#: An object put on what was dropped before needs this share of its footprint on tops level (within
#: :data:`PILE_LEVEL`, m) with the highest one under it.
MIN_SUPPORT, PILE_LEVEL = 0.6, 0.01
#: A spot where the palm, clearing what lies beside it, would release the object this much (m) higher than
#: the rim and the pile under it allow is not used.
MAX_EXTRA_FALL = 0.03
#: How many places in the box a drop tries (best first, this far apart, m) before it fails ``unreachable``.
DROP_CANDIDATES, SPOT_SPREAD = 24, 0.04
#: The whole drop fails with ``timeout`` after this many simulated seconds.
DROP_TIMEOUT = 10.0

Footprint = tuple[np.ndarray, np.ndarray, float]


@dataclass(frozen=True)
class DropTarget(PlaceTarget):
    """Where a held object goes in the box: the grip-site position of the ``release``, the gripper ``yaw``
    there, the ``footprint`` (centre xy, half extents xy, top z when it lies there), and whether the gripper
    takes the quarter turn there instead of the least one (``turned``)."""

    footprint: Footprint
    turned: bool = False


def box_floor(robot: Robot) -> float:
    """The height (m) of the box's inner bottom, the floor of the first drops."""
    return robot.world.scene.table.height + robot.world.scene.box.wall


def drop_targets(robot: Robot, grip: Grasp, gripper_yaw: float, count: int = DROP_CANDIDATES,
                 taken: typing.Sequence[Footprint] = (), hand: str | None = None) -> list[DropTarget]:
    """The best places to release a held object in the box, best first, at least :data:`SPOT_SPREAD` apart,
    none overlapping the footprints ``taken`` (promised to another drop: nothing lies there yet to put this
    one on, and that drop will need the room).

    The gripper turns by the least angle that aligns the object with the box's walls, or by the quarter
    turn beside it (a cylinder: not at all, or a quarter turn); the palm, long across the grip, then lies
    the other way over what stands beside. A place is a point
    of a grid of :data:`SPOT_STEP` inside the walls (keeping :data:`SPOT_MARGIN` from the walls the open pads
    go down beside, :data:`SPOT_MARGIN_ALONG` from the others); lower is
    better (the box bottom while there is room, else the lowest of what was dropped before), then the
    lesser turn, then nearer
    to the box's corner closest to the shoulder of ``hand`` (None: to the robot), so that the box fills
    from the corner the arm reaches best. No place puts the object under a parked hand
    (:func:`robot_sim.reach.under_parked_hand`): an arm going home would knock it. The places that leave
    room for every object still on the table come first (:func:`_leaving_room`).
    """
    size = np.array(grip.size[:2])
    if grip.shape == "cylinder":  # any yaw holds it: the palm may lie either way across the box
        turns = [(gripper_yaw, size / 2), (gripper_yaw - math.copysign(math.pi / 2, gripper_yaw), size / 2)]
    else:
        options = []
        for k in range(4):  # object yaw k * 90 deg; the gripper is symmetric, so half turns are free
            g = k * math.pi / 2 - grip.yaw_offset
            turn = (g - gripper_yaw + math.pi / 2) % math.pi - math.pi / 2
            options.append((abs(turn), k % 2, gripper_yaw + turn))
        options.sort()
        # the least turn that aligns it with the walls, and the quarter turn beside it
        turns = [(yaw, size[::-1] / 2 if odd else size / 2) for _, odd, yaw in (options[0], next(o for o in options if o[1] != options[0][1]))]
    base = np.asarray(robot.world.scene.robot.base) if hand is None else robot.data.xpos[robot.world.body(hand[0] + "_shoulder")][:2]
    spots = [_spots(robot, half, yaw, base, taken, must_fit=order > 0) for order, (yaw, half) in enumerate(turns)]
    centres, floors, distances = (np.concatenate([s[k] for s in spots]) for k in range(3))
    turn = np.repeat(np.arange(len(turns)), [len(s[0]) for s in spots])
    best = np.lexsort((distances, turn, np.round(floors, 2)))  # lower first, then the lesser turn, then the corner
    ranked = ((centres[i], floors[i], *turns[turn[i]], turn[i] > 0) for i in best)
    return _leaving_room(robot, grip.object, _targets(robot, grip, ranked, count))


def _leaving_room(robot: Robot, name: str, targets: list[DropTarget]) -> list[DropTarget]:
    """``targets`` with those that leave room in the box for every object still on the table first, each in
    its order: a small object put in the middle of the box could leave no straight run long enough for a
    long one. Room for an object is a spot on the bottom or on a pile (:func:`_spots`, either way round)
    off the target's footprint."""
    if len(targets) < 2:
        return targets
    base = np.asarray(robot.world.scene.robot.base)
    rooms = []  # per object still on the table: its half extents and the centres of its spots, either way round
    for other in robot.world.scene.names:
        if other == name or other in robot.dropped or robot.holder(other) is not None:
            continue
        obs = robot.look(other)
        if obs.visible:
            half = np.asarray(obs.size[:2], float) / 2
            rooms.append([(h, _spots(robot, h, yaw, base, (), must_fit=True)[0]) for h, yaw in ((half, 0.0), (half[::-1], math.pi / 2))])
    if not rooms:
        return targets
    at, spans = np.array([t.footprint[0] for t in targets]), np.array([t.footprint[1] for t in targets])
    roomy = np.ones(len(targets), bool)
    for ways in rooms:  # some spot of it, either way round, off each target's footprint
        room = np.zeros(len(targets), bool)
        for h, c in ways:
            room |= ~np.all(np.abs(c[None] - at[:, None]) < (h + SPOT_GAP / 2 + spans)[:, None], axis=2).all(axis=1)
        roomy &= room
    return [t for t, r in zip(targets, roomy) if r] + [t for t, r in zip(targets, roomy) if not r]


def _targets(robot: Robot, grip: Grasp, ranked: typing.Iterable, count: int) -> list[DropTarget]:
    """Of the ``ranked`` spots (centre, floor, gripper yaw, half extents, quarter turn; best first), up to
    ``count`` places at least :data:`SPOT_SPREAD` apart where the hand clears what lies beside them and no
    parked hand comes down (see :func:`drop_targets`)."""
    box, table = robot.world.scene.box, robot.world.scene.table
    # the palm, long across the grip, reaches over what lies in the box beside the spot: it must clear it
    tops = [((pc[0], pc[1]), (2 * ph[0], 2 * ph[1]), 0.0, top) for pc, ph, top in robot.placed]
    rim_release = table.height + box.height + RIM_CLEARANCE - grasping.PALM_ABOVE_SITE
    parked = [robot.parked_hand(side) for side in robot.arms]
    targets: list[DropTarget] = []
    released = np.empty((0, 2))
    for spot, floor, yaw, half, turned in ranked:
        if np.any(np.linalg.norm(released - spot, axis=1) < SPOT_SPREAD):
            continue
        palm = grasping.palm_rectangle(spot, yaw)
        beside = max((top for c, sz, r, top in tops if rects_overlap(palm, (c, sz, r))), default=-math.inf)
        pads = grasping.pad_rectangles(spot, yaw, grip.width + RELEASE_OPENING)
        below_pads = max((top for c, sz, r, top in tops for pad in pads if rects_overlap(pad, (c, sz, r))), default=-math.inf)
        # the fingers go down into the box as far as the palm and the pads (hanging lower, beside the
        # object) clear the rim and what lies beside the spot, and no further than the pile under it
        release_z = max(floor + RELEASE_GAP + grip.depth, rim_release)
        clear_z = max(beside + RIM_CLEARANCE - grasping.PALM_ABOVE_SITE,
                      below_pads + RIM_CLEARANCE + grasping.PAD_TIP_BELOW_SITE)
        if clear_z > release_z + MAX_EXTRA_FALL:
            continue  # released that high above the pile it would fall too far and might tip over
        release_z = max(release_z, clear_z)
        top = release_z - grip.depth + grip.height
        if any(under_parked_hand(hand, ((spot[0], spot[1]), tuple(2 * half), 0.0), top) for hand in parked):
            continue  # a parked hand would come down on it
        targets.append(DropTarget(release=np.array([spot[0], spot[1], release_z]), yaw=float(yaw),
                                  footprint=(spot, half + SPOT_GAP / 2, top), turned=bool(turned)))
        released = np.vstack([released, spot])
        if len(targets) == count:
            break
    return targets


def _spots(robot: Robot, half: np.ndarray, yaw: float, base: np.ndarray, taken: typing.Sequence[Footprint], must_fit: bool):
    """The grid spots in the box for an object of half extents ``half`` held at gripper ``yaw``, none on
    ``taken``: their centres, the floor each lies on (the box bottom or what was dropped there) and its
    distance to the box's corner nearest ``base`` (see :func:`drop_targets`), as arrays. Where the margins
    leave no room, the spots on the box's middle lines, unless it ``must_fit`` (then none)."""
    box = robot.world.scene.box
    centre = np.asarray(box.centre)
    # the open pads go down beside the object's sides across the closing direction, and not beside the others
    along_y = abs(math.cos(yaw)) >= abs(math.sin(yaw))  # the fingers close along y (top_down: the yawed y axis)
    margin = np.array([SPOT_MARGIN, SPOT_MARGIN])
    beyond = max(0.0, grasping.PAD_WIDTH / 2 - half[0 if along_y else 1])  # the pads' edges beyond a narrow object
    margin[0 if along_y else 1] = SPOT_MARGIN_ALONG + beyond
    room = np.asarray(box.inner_size) / 2 - half - margin
    if must_fit and np.any(room < 0):
        return np.empty((0, 2)), np.empty(0), np.empty(0)
    room = np.maximum(room, 0.0)
    corners = [centre + np.array([sx, sy]) * room for sx in (-1, 1) for sy in (-1, 1)]
    corner = min(corners, key=lambda c: float(np.linalg.norm(c - base)))
    axes = [np.linspace(-r, r, max(1, int(2 * r / SPOT_STEP) + 1)) for r in room]
    grid = centre + np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)
    free = np.ones(len(grid), bool)
    for tc, th, _ in taken:
        free &= ~np.all(np.abs(grid - tc) < half + SPOT_GAP / 2 + th, axis=1)
    grid = grid[free]
    # per pile: whether each spot lies on it, the area bearing it there, and its top
    floor0 = box_floor(robot)
    piles = [(pc, ph, _bearing(robot, i, ph), top) for i, (pc, ph, top) in enumerate(robot.placed)]
    on = np.array([_overlap(pc, ph, grid, half) > 0 for pc, ph, _, _ in piles], bool).reshape(len(piles), len(grid))
    borne = np.array([_overlap(pc, bh, grid, half) for pc, _, bh, _ in piles]).reshape(len(piles), len(grid))
    tops = np.array([top for *_, top in piles]).reshape(-1, 1)
    under = on.any(axis=0)
    floor = np.where(under, np.where(on, tops, -np.inf).max(axis=0, initial=-np.inf), floor0)
    support = np.where(on & (tops > floor - PILE_LEVEL), borne, 0.0).sum(axis=0)
    keep = ~under | (support >= MIN_SUPPORT * np.prod(2 * half))  # else it would lie on an edge and tip over
    return grid[keep], floor[keep], np.linalg.norm(grid[keep] - corner, axis=1)


def _overlap(c1: np.ndarray, h1: np.ndarray, c2: np.ndarray, h2: np.ndarray) -> np.ndarray:
    """The area (m^2) two axis-aligned rectangles (centres, half extents) share; of many at once where
    ``c2`` holds one centre per row."""
    return np.prod(np.clip(np.minimum(c1 + h1, c2 + h2) - np.maximum(c1 - h1, c2 - h2), 0, None), axis=-1)


def _bearing(robot: Robot, index: int, half: np.ndarray) -> np.ndarray:
    """The half extents of what bears an object put on the pile ``robot.placed[index]`` (footprint half
    extents ``half``): of an upright cylinder, the square inside its circle (an object on the corners of the
    square round it lies on air and falls off); else the footprint."""
    name = robot.dropped[index] if index < len(robot.dropped) else None
    if name is None:
        return half
    obs = robot.look(name)
    shape = obs.shape if obs.visible else robot.world.scene.object(name).shape
    return (half - SPOT_GAP / 2) / math.sqrt(2) if shape == "cylinder" else half


def plan_drop(robot: Robot, hand: str, q0: np.ndarray, start: np.ndarray, grip: Grasp, gripper_yaw: float,
              taken: typing.Sequence[Footprint] = (), tried: typing.Sequence[np.ndarray] = ()):
    """The first of :func:`drop_targets` (none on ``taken``) that the arm reaches from posture ``q0``
    (grip site at ``start``), not within :data:`SPOT_SPREAD` of a release position ``tried`` before, with
    its via-points and the reach; None when it reaches none (:func:`robot_sim.place.plan_place`)."""
    return plan_place(robot, hand, q0, start, grip, drop_targets(robot, grip, gripper_yaw, taken=taken, hand=hand), tried, SPOT_SPREAD)


class Drop(Place):
    """Carry a held object over the box, release it and retreat to the park posture.

    Args:
        robot: the robot.
        name: the object; it must be held (by ``hand`` when given).
        hand: the holding hand, or None to use whichever holds ``name``.
        taken: footprints in the box promised to another drop (the other arm's), not to be used.

    The places are :func:`drop_targets` (asked again on every re-aim); the carry, the re-aims after a stall
    and the recovery (put back where it was lifted from, then fail with the first cause) are
    :class:`robot_sim.place.Place`'s. It fails ``missed the box`` when the released object does not rest
    in the box.

    Once started it knows ``footprint`` (where in the box it puts the object), ``path`` (via-points:
    position and rotation) and ``release``.
    """

    timeout = DROP_TIMEOUT
    spread = SPOT_SPREAD

    def __init__(self, robot: Robot, name: str, hand: str | None = None, taken: typing.Sequence[Footprint] = ()):
        super().__init__(robot, name, hand)
        self.taken = list(taken)

    @property
    def footprint(self) -> Footprint:
        return self.target.footprint

    def candidates(self, gripper_yaw: float) -> list[DropTarget]:
        return drop_targets(self.robot, self.grip, gripper_yaw, taken=self.taken, hand=self.hand)

    def _settled(self) -> str:
        bottom = self.release[2] - self.grip.depth
        released = (np.array([*self.release[:2], bottom + self.grip.height / 2]), self.yaw + self.grip.yaw_offset, np.array(self.grip.size), self.grip.shape)
        if not in_box(self.robot, self.object, released):
            return MISSED_BOX
        self.robot.dropped.append(self.object)
        self.robot.placed.append(self.footprint)
        return ""
