"""Random clean-up scenes, as a user with their own table, objects and box would set them up.

:func:`random_scene` draws, from one seed:

* 2-10 objects (or as many as asked), boxes and upright cylinders of random sizes and masses within the
  grasp envelope (:mod:`robot_sim.grasp`): 1-25 cm tall, at most the gripper's opening across, 0.05-3 kg,
  at any yaw;
* stacks of two or three (flat supports, smaller objects on top) and objects hidden from the head camera
  behind a stack or a tall object;
* the box sized for the objects, as a user picks a box for what lies on the table (:func:`box_inner_size`:
  a floor of 1.5 times their footprints side by side, each with 3 cm around it), anywhere on the table
  that an arm reaches over all of;
* positions where at least one arm can lift the object and drop it into the box, with a gripper's width
  of free space around each object: a user would not put an object where the robot cannot clear it away.
  The answer is arm choice's own (:func:`tasks.cleanup.doable.pick_and_drop`, asked of the built world
  from the arms' start posture); quick tests of the IK on the robot alone find candidate spots first.
  Excluded, so: layouts with an object that neither arm can both grasp and carry into the empty box (it
  would need a hand-over), objects the box's walls leave no grasp of (a low object close to a wall, where
  the 25 cm palm, clear of the rim, would leave the pads less than 1 cm of it:
  :func:`robot_sim.skills.fixture_in_the_way`), and object sets that need a larger box than one arm
  reaches over;
* demonstrations that show random admissible orders (what lies on top first, what hides an object from
  the head camera before it: the robot has to clear the view before it can take a hidden object; and a
  neighbour so close and tall that the palm, clear of its top, leaves the pads too little of a low object),
  with the hands of the person chosen at random: the model abstracts them away.

The same seed gives the same scene and demonstrations. Nothing here knows how the robot's skills work
beyond their envelope and the IK reachability that the skills check themselves.
"""

from __future__ import annotations

import dataclasses
import math
import random
import typing
from dataclasses import dataclass
from typing import Any

import numpy as np

from robot_sim import grasp as grasping
from robot_sim.control import top_down
from robot_sim.reach import ReachModel
from robot_sim.scene import Box, Scene, SceneObject, Table, scene_to_dict, validate, SceneError
from tasks.cleanup.scene_checks import clearing, occlusion
from ttm.demonstration import Demonstration, Segment

#: Objects drawn when none is asked for.
MIN_OBJECTS, MAX_OBJECTS = 2, 10
#: Free space (m) kept around each object or stack: an open gripper's pad and margin on each side.
CLEARANCE = 0.045
#: The box a user picks for the objects on the table: a floor of :data:`BOX_ROOM` times their footprints side by
#: side, each with :data:`BOX_GAP` (m) of room around it for the fingers; inner sides (m) within these bounds
#: (a box larger than :data:`BOX_LARGEST` does not fit where an arm reaches over all of it: the objects are drawn again).
BOX_ROOM, BOX_GAP = 1.5, 0.03
BOX_SMALLEST, BOX_LARGEST = (0.26, 0.2), (0.56, 0.4)
#: Head camera position (x, y) on the table's plane: "behind" means further along the ray from it.
CAMERA_XY = (0.01, 0.0)
#: The shoulders (x, y), the horizontal span (m) and the band of x beyond which no grasp on the table is
#: reachable, and how far (m) across the middle an arm reaches: a quick test before the IK's.
SHOULDERS_XY = {"right": (0.10, -0.24), "left": (0.10, 0.24)}
ARM_SPAN, X_BAND, ACROSS = 0.68, (0.18, 0.74), 0.42
#: Gap (m) between a hidden object and the group that hides it; the least height of a group that hides
#: and the greatest of an object hidden.
HIDDEN_GAP = (0.005, 0.02)
HIDING_HEIGHT, HIDDEN_HEIGHT = 0.12, 0.04
#: Demonstrations per scene.
DEMONSTRATIONS = 3
_NAMES = ("apple_juice", "biscuits", "bowl", "can", "candle", "chips", "coffee", "crackers", "cup", "flour",
          "glue", "honey", "jam", "jar", "juice", "ketchup", "lentils", "milk", "mug", "napkins", "noodles",
          "oats", "pasta", "pepper", "rice", "salt", "soap", "soup", "spices", "sponge", "sugar", "tape",
          "tea", "tissues", "tofu", "tuna", "vinegar", "wafers", "yogurt", "zwieback")
_ATTEMPTS = 400


@dataclass(frozen=True)
class RandomScene:
    """A generated scene with demonstrations for it.

    Attributes:
        seed: what generated it (``random_scene(seed, objects)`` gives it again).
        scene: the scene.
        demonstrations: lift/drop demonstrations in random admissible orders.
        stacks: each stack bottom first.
        occluded: the objects the head camera does not see at the start.
    """

    seed: int
    scene: Scene
    demonstrations: tuple[Demonstration, ...]
    stacks: tuple[tuple[str, ...], ...] = ()
    occluded: tuple[str, ...] = ()

    def summary(self) -> dict[str, Any]:
        """A JSON-able description: object count, names, shapes, stacks, occluded objects, box pose."""
        b = self.scene.box
        return {
            "seed": self.seed,
            "objects": len(self.scene.objects),
            "names": list(self.scene.names),
            "shapes": {o.name: o.shape for o in self.scene.objects},
            "stacks": [list(s) for s in self.stacks],
            "occluded": list(self.occluded),
            "box": {"centre": [round(c, 4) for c in b.centre], "inner_size": [round(c, 4) for c in b.inner_size], "height": round(b.height, 4)},
        }

    def to_dict(self) -> dict[str, Any]:
        """The scene as a scene JSON document (``ttm mission cleanup --scene`` reads it)."""
        return dict(scene_to_dict(self.scene), description=f"random scene, seed {self.seed}")


def random_scene(seed: int, objects: int | None = None) -> RandomScene:
    """The random scene of ``seed`` with ``objects`` objects (None: 2-10, drawn from the seed).

    Raises:
        ValueError: for a count outside 1..10, or when no layout is found (it names the seed).
    """
    if objects is not None and (isinstance(objects, bool) or not isinstance(objects, int) or not 1 <= objects <= MAX_OBJECTS):
        raise ValueError(f"--objects must be an integer from 1 to {MAX_OBJECTS}, got {objects!r}")
    rng = random.Random(seed)
    n = objects if objects is not None else rng.randint(MIN_OBJECTS, MAX_OBJECTS)
    for _ in range(60):  # a layout that does not fit starts over from a new box
        built = _Layout(rng, n).build()
        if built is None:
            continue
        scene, stacks = built
        scene = Scene(objects=scene.objects, table=scene.table, box=scene.box, source=f"random scene {seed}")
        beside = clearing(scene)
        if beside is None:
            continue  # an object that no arm both lifts and drops into the box (as the mission asks it)
        seen = occlusion(scene)
        if seen is not None:  # else an object is hidden by the box, not by objects the robot can clear
            occluded, hidden_by = seen
            first = {n: hidden_by.get(n, set()) | beside[n] for n in scene.names}
            return RandomScene(seed, scene, _demonstrations(rng, scene, first), stacks, occluded)
    raise ValueError(f"random scene {seed}: no layout of {n} objects found")


class _Layout:
    """One try at a layout: a box, then groups (single objects, stacks, hidden ones) placed one by one."""

    def __init__(self, rng: random.Random, n: int):
        self.rng, self.n = rng, n
        self.table = Table()
        self.reach = ReachModel()
        self.camera = _head_camera(self.reach.model)
        self.names = rng.sample(_NAMES, n)
        self.objects: list[SceneObject] = []
        self.footprints: list[tuple[tuple[float, float], float]] = []  # (centre, radius) of placed groups
        self.stacks: list[tuple[str, ...]] = []

    def build(self) -> tuple[Scene, tuple[tuple[str, ...], ...]] | None:
        groups = self._groups()
        self.box = self._box([o for _, objs in groups for o in objs])
        if self.box is None:
            return None
        for kind, objs in groups:
            if kind == "stack":
                placed = self._stack(objs)
            elif kind == "hidden":
                placed = self._hidden(objs)
            else:
                placed = self._single(objs[0])
            if not placed and kind != "single":
                placed = all(self._single(o) for o in objs)  # the group apart, each object on its own
            if not placed:
                return None
        scene = Scene(objects=tuple(self.objects), table=self.table, box=self.box)
        try:
            validate(scene)
        except SceneError:
            return None
        return scene, tuple(self.stacks)

    def _groups(self) -> list[tuple[str, list[SceneObject]]]:
        """Every object, drawn before the box is (so that the box can be sized for them, as a user picks a box
        for what lies on the table), in groups: ``single``, ``stack`` (bottom first) and ``hidden`` (the
        group in front first, the low object it hides last)."""
        rng = self.rng
        remaining = list(self.names)
        groups: list[tuple[str, list[SceneObject]]] = []
        while remaining:
            kind, size, objs = rng.random(), 1, None
            if len(remaining) >= 2 and kind < 0.3:
                size = min(len(remaining), rng.choice((2, 2, 3)))
                objs = self._stack_objects(remaining[:size])
                group = "stack"
            elif len(remaining) >= 2 and kind < 0.45:
                size = min(len(remaining), rng.choice((2, 2, 3)))
                objs = self._hidden_objects(remaining[:size])
                group = "hidden"
            if objs is None:
                size, group, objs = 1, "single", [self._draw(remaining[0])]
            groups.append((group, objs))
            remaining = remaining[size:]
        return groups

    # -- what to place ------------------------------------------------------------------------------

    def _draw(self, name: str, max_height: float = 0.25, max_width: float = 0.20, flat: bool = False) -> SceneObject:
        """An object within the envelope: shape, size, mass; ``flat`` ones can carry others."""
        rng = self.rng
        cylinder = not flat and rng.random() < 0.3
        if flat:
            height = rng.uniform(0.02, min(0.08, max_height))
        else:
            height = rng.choice((rng.uniform(0.01, 0.025), rng.uniform(0.03, 0.12), rng.uniform(0.03, 0.12), rng.uniform(0.12, 0.25)))
            height = min(height, max_height)
        stand = max(0.03, height / 3)  # tall objects get a footprint they stand on
        grip = rng.uniform(max(0.03, min(stand, grasping.MAX_GRIP_WIDTH)), min(grasping.MAX_GRIP_WIDTH - 0.01, max_width))
        if cylinder:
            size = (grip, grip, height)
        else:
            other = rng.uniform(max(stand, 0.04), max(max(stand, 0.04), max_width))
            size = (other, grip, height) if rng.random() < 0.7 else (grip, other, height)
        volume = size[0] * size[1] * height * (math.pi / 4 if cylinder else 1.0)
        mass = min(grasping.MAX_PAYLOAD, max(0.05, volume * rng.uniform(150, 900)))
        colour = tuple(round(rng.uniform(0.15, 0.95), 3) for _ in range(3)) + (1.0,)
        return SceneObject(name=name, size=tuple(round(s, 4) for s in size), mass=round(mass, 3), colour=colour,
                           shape="cylinder" if cylinder else "box")

    # -- where ----------------------------------------------------------------------------------------

    def _box(self, objects: typing.Sequence[SceneObject]) -> Box | None:
        """A box for ``objects`` (see :func:`box_inner_size`) where an arm reaches over all of its inside;
        None when the objects need a larger box than fits on the table (or no place is found)."""
        rng = self.rng
        inner = box_inner_size(objects, rng.random() < 0.5)
        if inner is None:
            return None
        height = rng.uniform(0.08, 0.15)
        b = Box(centre=(0.0, 0.0), inner_size=inner, height=height)
        t = self.table
        for _ in range(_ATTEMPTS):
            cx = rng.uniform(t.centre[0] - t.size[0] / 2 + b.outer_size[0] / 2, t.centre[0] + t.size[0] / 2 - b.outer_size[0] / 2)
            cy = rng.uniform(t.centre[1] - t.size[1] / 2 + b.outer_size[1] / 2, t.centre[1] + t.size[1] / 2 - b.outer_size[1] / 2)
            box = Box(centre=(round(cx, 3), round(cy, 3)), inner_size=inner, height=round(height, 3))
            self.box_sides = self._box_sides(box)
            if self.box_sides:
                return box
        return None

    def _box_sides(self, box: Box) -> list[str]:
        """The arms that reach over the whole inside of the box (its centre and corners, above the rim)."""
        z = self.table.height + box.height + 0.10
        ix, iy = (s / 2 - 0.05 for s in box.inner_size)
        points = [(0, 0), (-ix, -iy), (ix, -iy), (-ix, iy), (ix, iy)]
        poses = [(np.array([box.centre[0] + dx, box.centre[1] + dy, z]), top_down(0.0)) for dx, dy in points]
        return [side for side in ("right", "left") if all(self.reach.reach(side, [p]).reachable for p in poses)]

    def _fits(self, centre: tuple[float, float], radius: float) -> bool:
        t, b = self.table, self.box
        x, y = centre
        if abs(x - t.centre[0]) > t.size[0] / 2 - radius or abs(y - t.centre[1]) > t.size[1] / 2 - radius:
            return False
        if not self._in_view(x, y, radius):
            return False
        bx, by = b.outer_size[0] / 2 + CLEARANCE, b.outer_size[1] / 2 + CLEARANCE
        dx, dy = max(abs(x - b.centre[0]) - bx, 0.0), max(abs(y - b.centre[1]) - by, 0.0)
        if math.hypot(dx, dy) < radius:
            return False
        return all(math.hypot(x - c[0], y - c[1]) >= radius + r + CLEARANCE - 1e-9 for c, r in self.footprints)

    def _in_view(self, x: float, y: float, radius: float) -> bool:
        """Whether the group's footprint lies in the head camera's image (with a margin): the robot sees its table."""
        cam_pos, cam_rot, tan_y, aspect = self.camera
        for dx, dy in ((radius, 0), (-radius, 0), (0, radius), (0, -radius)):
            local = (np.array([x + dx, y + dy, self.table.height]) - cam_pos) @ cam_rot
            depth = -local[2]
            if depth <= 0 or abs(local[1] / depth) > 0.92 * tan_y or abs(local[0] / depth) > 0.92 * tan_y * aspect:
                return False
        return True

    def _reachable(self, o: SceneObject, centre: tuple[float, float], z: float, yaw: float) -> bool:
        """Some arm that reaches the box also reaches this object's grasp."""
        plan = grasping.plan(np.array([centre[0], centre[1], z]), np.array(o.size), yaw, z + o.size[2] / 2 + 0.05)
        return plan is not None and any(
            _within_span(side, centre) and self.reach.reach(side, plan.poses()).reachable for side in self.box_sides
        )

    def _spot(self, objs: list[SceneObject], radius: float) -> tuple[float, float, float] | None:
        """(x, y, yaw_deg) for a group whose members every one can be grasped there by an arm of the box."""
        rng, t = self.rng, self.table
        for _ in range(_ATTEMPTS):
            x = rng.uniform(t.centre[0] - t.size[0] / 2 + radius, t.centre[0] + t.size[0] / 2 - radius)
            y = rng.uniform(t.centre[1] - t.size[1] / 2 + radius, t.centre[1] + t.size[1] / 2 - radius)
            yaw = rng.uniform(-180.0, 180.0)
            if not self._fits((x, y), radius):
                continue
            z = t.height
            ok = True
            for o in objs:
                if not self._reachable(o, (x, y), z + o.size[2] / 2, math.radians(yaw)):
                    ok = False
                    break
                z += o.size[2]
            if ok:
                return round(x, 4), round(y, 4), round(yaw, 1)
        return None

    def _add(self, objs: list[SceneObject], spot: tuple[float, float, float], radius: float) -> None:
        x, y, yaw = spot
        self.objects.append(dataclasses.replace(objs[0], pose=(x, y, yaw)))
        for below, o in zip(objs, objs[1:]):
            self.objects.append(dataclasses.replace(o, on=below.name, offset=(0.0, 0.0, round(self.rng.uniform(-30, 30), 1))))
        self.footprints.append(((x, y), radius))
        if len(objs) > 1:
            self.stacks.append(tuple(o.name for o in objs))

    def _single(self, o: SceneObject) -> bool:
        for _ in range(5):  # a smaller one (no larger than the box was sized for) may fit where this one does not
            radius = math.hypot(o.size[0], o.size[1]) / 2
            spot = self._spot([o], radius)
            if spot is not None:
                self._add([o], spot, radius)
                return True
            o = self._draw(o.name, max_height=o.size[2], max_width=max(o.size[:2]), flat=o.shape == "box" and o.size[2] <= 0.08)
        return False

    def _stack_objects(self, names: list[str]) -> list[SceneObject] | None:
        """Objects for a stack, bottom first: flat supports, each on top inside its support's footprint."""
        objs = [self._draw(names[0], flat=True, max_width=0.2)]
        for name in names[1:]:
            below = objs[-1]
            room = min(below.size[0], below.size[1])
            height_left = 0.25 - sum(o.size[2] for o in objs)
            if room < 0.04 or height_left < 0.02:
                break
            objs.append(self._draw(name, max_height=min(0.12, height_left), max_width=room, flat=name != names[-1]))
        return objs if len(objs) == len(names) else None

    def _stack(self, objs: list[SceneObject]) -> bool:
        radius = math.hypot(objs[0].size[0], objs[0].size[1]) / 2
        spot = self._spot(objs, radius)
        if spot is None:
            return False
        self._add(objs, spot, radius)
        return True

    def _hidden_objects(self, names: list[str]) -> list[SceneObject] | None:
        """A hiding group (a tall object or a stack, bottom first) followed by the low object it hides."""
        low = self._draw(names[-1], max_height=HIDDEN_HEIGHT, max_width=0.12)
        for _ in range(8):
            if len(names) > 2:
                front = self._stack_objects(names[:-1])
            else:
                front = [self._draw(names[0], max_height=0.25)]
                if front[0].size[2] < HIDING_HEIGHT:
                    front = [dataclasses.replace(front[0], size=(*front[0].size[:2], round(self.rng.uniform(HIDING_HEIGHT, 0.25), 4)))]
            if front is not None and sum(o.size[2] for o in front) >= HIDING_HEIGHT:
                return [*front, low]
        return None

    def _hidden(self, objs: list[SceneObject]) -> bool:
        """A low object with a tall object or a stack right in front of it, as seen from the head camera.

        The low one is turned so that the fingers close on it sideways, not towards the one in front.
        """
        rng = self.rng
        front, low = objs[:-1], objs[-1]
        low_radius = math.hypot(low.size[0], low.size[1]) / 2
        spot = self._spot([low], low_radius)
        if spot is None:
            return False
        x, y, _ = spot
        ux, uy = x - CAMERA_XY[0], y - CAMERA_XY[1]
        norm = math.hypot(ux, uy)
        ux, uy = ux / norm, uy / norm
        ray = math.atan2(uy, ux)
        grip_y = low.size[1] <= grasping.MAX_GRIP_WIDTH
        low_yaw = math.degrees(ray) + (0.0 if grip_y else 90.0)
        low_half = (low.size[0] if grip_y else low.size[1]) / 2  # its extent along the camera's ray
        if not self._reachable(low, (x, y), self.table.height + low.size[2] / 2, math.radians(low_yaw)):
            return False
        for _ in range(8):
            base = front[0]
            yaw = rng.uniform(-math.pi, math.pi)
            # the front group's base reaches this far along the ray: beyond it and the gap, nothing overlaps
            extent = base.size[0] / 2 * abs(math.cos(yaw - ray)) + base.size[1] / 2 * abs(math.sin(yaw - ray))
            d = extent + low_half + rng.uniform(*HIDDEN_GAP)
            fx, fy = x - ux * d, y - uy * d
            radius = math.hypot(base.size[0], base.size[1]) / 2
            if not self._fits((fx, fy), radius):
                continue
            z, ok = self.table.height, True
            for o in front:
                ok = ok and self._reachable(o, (fx, fy), z + o.size[2] / 2, yaw)
                z += o.size[2]
            if ok:
                self._add([low], (x, y, round(low_yaw, 1)), low_radius)
                self._add(front, (round(fx, 4), round(fy, 4), round(math.degrees(yaw), 1)), radius)
                return True
        return False


def box_inner_size(objects: typing.Sequence[SceneObject], long_along_x: bool = True) -> tuple[float, float] | None:
    """The inner size (x, y) of the box a user would pick for ``objects`` (see :data:`BOX_ROOM`), its long side
    along x or y; None when they need more room than the largest box (:data:`BOX_LARGEST`)."""
    area = BOX_ROOM * sum((o.size[0] + BOX_GAP) * (o.size[1] + BOX_GAP) for o in objects)
    longest = max((max(o.size[:2]) for o in objects), default=0.0) + 2 * BOX_GAP
    long_side = min(BOX_LARGEST[0], max(BOX_SMALLEST[0], longest, math.sqrt(area * 1.6)))
    short_side = min(BOX_LARGEST[1], max(BOX_SMALLEST[1], area / long_side))
    if long_side * short_side < area - 1e-9:
        return None
    return (long_side, short_side) if long_along_x else (short_side, long_side)


def _head_camera(model) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Position, rotation, tan(half the vertical field of view) and aspect of the robot's head camera."""
    import mujoco

    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "head")
    aspect = model.vis.global_.offwidth / model.vis.global_.offheight
    return data.cam_xpos[cam].copy(), data.cam_xmat[cam].reshape(3, 3).copy(), math.tan(math.radians(model.cam_fovy[cam]) / 2), aspect


def _within_span(side: str, centre: tuple[float, float]) -> bool:
    sx, sy = SHOULDERS_XY[side]
    across = centre[1] if side == "right" else -centre[1]
    return X_BAND[0] <= centre[0] <= X_BAND[1] and across <= ACROSS and math.hypot(centre[0] - sx, centre[1] - sy) <= ARM_SPAN


def _demonstrations(rng: random.Random, scene: Scene, after: dict[str, set[str]]) -> tuple[Demonstration, ...]:
    """Demonstrations in random admissible orders: an object only after everything lying on it and
    everything ``after`` names for it (what hides it from the head camera, what keeps the hand off it)."""
    first = {n: set(after.get(n, ())) for n in scene.names}
    for o in scene.objects:
        if o.on is not None:
            first[o.on].add(o.name)
    demos = []
    for k in range(DEMONSTRATIONS):
        order: list[str] = []
        while len(order) < len(first):
            left = [n for n in scene.names if n not in order]
            ready = [n for n in left if first[n] <= set(order)] or left  # (views in a cycle: any order)
            order.append(ready[rng.randrange(len(ready))])
        tracks: dict[str, list[Segment]] = {"left": [], "right": []}
        t = rng.uniform(0.2, 0.6)
        for name in order:
            hand = rng.choice(("left", "right"))
            lift, drop = rng.uniform(0.9, 1.5), rng.uniform(0.8, 1.2)
            tracks[hand] += [Segment(round(t, 2), round(t + lift, 2), "lift", name),
                             Segment(round(t + lift, 2), round(t + lift + drop, 2), "drop", name)]
            t += lift + drop + rng.uniform(0.3, 0.9)
        demos.append(Demonstration(name=f"random_{k + 1}", tracks={h: tuple(s) for h, s in tracks.items()}))
    return tuple(demos)
