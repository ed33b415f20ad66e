"""Scene descriptions: the table, an open box, the objects on the table and the robot's start.

A scene is data (JSON) so that users can write their own. Every error names the file and the item::

    {
      "table": {"centre": [0.55, 0.0], "size": [0.8, 1.3], "height": 0.75},
      "box": {"centre": [0.36, -0.42], "inner_size": [0.36, 0.22], "height": 0.12},
      "robot": {"base": [0.0, 0.0]},
      "objects": [
        {"name": "rusk", "size": [0.11, 0.15, 0.05], "mass": 0.25, "colour": "#c8a060", "pose": [0.45, 0.0, 0]},
        {"name": "soy_milk", "size": [0.08, 0.14, 0.08], "mass": 0.3, "colour": "#f0f0e8", "on": "rusk"}
      ]
    }

Sizes are full extents in metres along the object's own x, y, z; ``pose`` is ``[x, y]`` or ``[x, y, yaw_deg]`` on
the table; ``"on": other`` stacks the object on another one, centred unless ``offset: [dx, dy]`` (in the
support's frame, with an optional yaw in degrees) says otherwise. ``"shape"`` is ``"box"`` (the default) or
``"cylinder"``: an upright cylinder whose ``size`` is ``[diameter, diameter, height]``. Yaw may be any angle.
The robot grasps objects from above, across their y extent (or x, when y is too wide for the gripper).
:func:`scene_to_dict` writes a scene back as such a document.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import random
from dataclasses import dataclass
from typing import Any
from xml.etree import ElementTree

from robot_sim.geometry import OVERLAP_TOLERANCE, rects_overlap
from robot_sim.jsonfile import Invalid, number, read_json, shown

#: Lengths and positions lie within +-1 km: far beyond a robot's table, and exact in the physics.
MAX_COORDINATE = 1000.0
#: Object masses (kg): from 1 g, so that MuJoCo's inertias stay far above its minimum (1e-15), to 100 kg, far
#: beyond any table-top object; whether an arm can lift one is decided when it tries (``too heavy``).
MIN_MASS, MAX_MASS = 0.001, 100.0
#: The smallest extent of an object (m): thinner objects are not solid to MuJoCo's contacts nor to a gripper.
MIN_SIZE = 0.005
#: The lowest table (m): its top is a 4 cm slab (``assets/arena.xml``) that stands on legs.
MIN_TABLE_HEIGHT = 0.05
#: Object shapes the scene format knows.
SHAPES = ("box", "cylinder")
#: Names the world uses for its own bodies.
RESERVED_NAMES = frozenset({"world", "table", "box", "floor"})


class SceneError(ValueError):
    """An impossible or malformed scene; the message names the file and the item."""


@dataclass(frozen=True)
class SceneObject:
    """An object of the scene: a box or an upright cylinder.

    Attributes:
        name: unique, used in action names (``lift soy_milk``).
        size: full extents (x, y, z) in metres, in the object's frame (a cylinder: diameter, diameter, height).
        mass: kilograms.
        colour: RGBA in 0..1.
        pose: ``(x, y, yaw_deg)`` on the table, or None when the object lies ``on`` another.
        on: the name of the object it lies on, or None.
        offset: ``(dx, dy, yaw_deg)`` from the support's centre, in the support's frame (only with ``on``).
        shape: ``box`` or ``cylinder``.
    """

    name: str
    size: tuple[float, float, float]
    mass: float
    colour: tuple[float, float, float, float]
    pose: tuple[float, float, float] | None = None
    on: str | None = None
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shape: str = "box"


@dataclass(frozen=True)
class Table:
    """The table: a slab whose top is at ``height``, centred at ``centre`` (x, y) with ``size`` (x, y)."""

    centre: tuple[float, float] = (0.55, 0.0)
    size: tuple[float, float] = (0.8, 1.3)
    height: float = 0.75


@dataclass(frozen=True)
class Box:
    """The open box on the table that objects are dropped into (a fixture: its pose is known to the robot)."""

    centre: tuple[float, float] = (0.36, -0.42)
    inner_size: tuple[float, float] = (0.36, 0.22)
    height: float = 0.12
    wall: float = 0.01

    @property
    def outer_size(self) -> tuple[float, float]:
        return (self.inner_size[0] + 2 * self.wall, self.inner_size[1] + 2 * self.wall)


@dataclass(frozen=True)
class RobotStart:
    """Where the robot stands and how it holds its arms at the start.

    Attributes:
        base: (x, y) of the torso; the table and objects are in world coordinates.
        right: 7 joint angles (rad) of the right arm, or None for the park posture.
        left: the same for the left arm.
    """

    base: tuple[float, float] = (0.0, 0.0)
    right: tuple[float, ...] | None = None
    left: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Placement:
    """Where an object starts: centre position (x, y, z) and yaw (rad)."""

    position: tuple[float, float, float]
    yaw: float


@dataclass(frozen=True)
class Scene:
    """A whole scene; ``placements()`` resolves the stacks into positions."""

    objects: tuple[SceneObject, ...]
    table: Table = Table()
    box: Box = Box()
    robot: RobotStart = RobotStart()
    source: str = "<scene>"

    def object(self, name: str) -> SceneObject:
        """The object called ``name``.

        Raises:
            KeyError: when there is none.
        """
        for o in self.objects:
            if o.name == name:
                return o
        raise KeyError(f"{self.source}: no object {name!r} (have {', '.join(self.names)})")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.objects)

    def placements(self) -> dict[str, Placement]:
        """Start position and yaw of every object, supports resolved first."""
        out: dict[str, Placement] = {}

        def place(o: SceneObject) -> Placement:
            if o.name in out:
                return out[o.name]
            if o.on is None:
                assert o.pose is not None
                x, y, yaw_deg = o.pose
                p = Placement((x, y, self.table.height + o.size[2] / 2), math.radians(yaw_deg))
            else:
                support = self.object(o.on)
                sp = place(support)
                c, s = math.cos(sp.yaw), math.sin(sp.yaw)
                dx, dy, yaw_deg = o.offset
                top = sp.position[2] + support.size[2] / 2
                p = Placement(
                    (sp.position[0] + c * dx - s * dy, sp.position[1] + s * dx + c * dy, top + o.size[2] / 2),
                    sp.yaw + math.radians(yaw_deg),
                )
            out[o.name] = p
            return p

        for o in self.objects:
            place(o)
        return out

    def jittered(self, rng: random.Random, amount: float = 0.01) -> "Scene":
        """A copy with every object moved by up to ``amount`` metres in x and y (stacked ones on their support).

        Raises:
            SceneError: when the moved objects would overlap.
        """
        moved = []
        for o in self.objects:
            dx, dy = rng.uniform(-amount, amount), rng.uniform(-amount, amount)
            if o.on is None:
                assert o.pose is not None
                moved.append(dataclasses.replace(o, pose=(o.pose[0] + dx, o.pose[1] + dy, o.pose[2])))
            else:
                moved.append(dataclasses.replace(o, offset=(o.offset[0] + dx, o.offset[1] + dy, o.offset[2])))
        scene = dataclasses.replace(self, objects=tuple(moved), source=f"{self.source} (jittered)")
        validate(scene)
        return scene


def load_scene(path: str | os.PathLike) -> Scene:
    """Read and check a scene JSON file.

    Raises:
        SceneError: for unreadable JSON, missing or wrong fields, an unknown ``on`` target, overlapping objects.
    """
    source = os.fspath(path)
    return scene_from_dict(read_json(source, "scene", SceneError), source)


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """The JSON document of ``scene`` (:func:`scene_from_dict` reads it back to an equal scene)."""

    def obj(o: SceneObject) -> dict[str, Any]:
        d: dict[str, Any] = {"name": o.name, "shape": o.shape, "size": list(o.size), "mass": o.mass, "colour": list(o.colour)}
        if o.on is None:
            d["pose"] = list(o.pose or (0.0, 0.0, 0.0))
        else:
            d["on"], d["offset"] = o.on, list(o.offset)
        return d

    t, b, r = scene.table, scene.box, scene.robot
    robot: dict[str, Any] = {"base": list(r.base)}
    robot.update({side: list(q) for side, q in (("right", r.right), ("left", r.left)) if q is not None})
    return {
        "table": {"centre": list(t.centre), "size": list(t.size), "height": t.height},
        "box": {"centre": list(b.centre), "inner_size": list(b.inner_size), "height": b.height, "wall": b.wall},
        "robot": robot,
        "objects": [obj(o) for o in scene.objects],
    }


def scene_from_dict(doc: Any, source: str = "<scene>") -> Scene:
    """Build and check a Scene from a parsed JSON document; ``source`` names it in errors.

    Raises:
        SceneError: as :func:`load_scene`.
    """
    if not isinstance(doc, dict):
        raise SceneError(f"{source}: a scene is a JSON object with 'objects'")
    unknown = set(doc) - {"objects", "table", "box", "robot", "description"}
    if unknown:
        raise SceneError(f"{source}: unknown key(s) {', '.join(sorted(unknown))}")
    raw = doc.get("objects")
    if not isinstance(raw, list) or not raw:
        raise SceneError(f"{source}: 'objects' must be a non-empty list")
    objects = tuple(_object(o, f"{source}: objects[{i}]") for i, o in enumerate(raw))
    table = _table(doc.get("table", {}), f"{source}: table")
    box = _box(doc.get("box", {}), f"{source}: box")
    robot = _robot(doc.get("robot", {}), f"{source}: robot")
    scene = Scene(objects=objects, table=table, box=box, robot=robot, source=source)
    validate(scene)
    return scene


def validate(scene: Scene) -> None:
    """Check that the scene can exist: unique names, known supports, no cycles, on the table, no overlaps.

    Raises:
        SceneError: naming the first problem found.
    """
    src = scene.source
    seen: set[str] = set()
    for o in scene.objects:
        if o.name in seen:
            raise SceneError(f"{src}: object {o.name!r} appears twice")
        seen.add(o.name)
    for o in scene.objects:
        if o.on is not None and o.on not in seen:
            raise SceneError(f"{src}: object {o.name!r}: unknown 'on' target {shown(o.on)} (have {', '.join(sorted(seen))})")
        chain, cur = [o.name], o
        while cur.on is not None:
            if cur.on in chain:
                raise SceneError(f"{src}: object {o.name!r}: objects lie on each other in a cycle ({' -> '.join(chain + [cur.on])})")
            chain.append(cur.on)
            cur = scene.object(cur.on)
    t = scene.table
    if not t.height >= MIN_TABLE_HEIGHT:
        raise SceneError(f"{src}: table: 'height' must be at least {MIN_TABLE_HEIGHT} m (a 4 cm top on legs), got {t.height!r}")
    placed = scene.placements()
    body = _robot_body(scene.robot)
    if rects_overlap(body, (t.centre, t.size, 0.0)):
        raise SceneError(f"{src}: robot: its base {list(scene.robot.base)} puts its body inside the table")
    _check_joints(scene.robot, src)
    for o in scene.objects:
        if o.on is not None:
            dx, dy, _ = o.offset
            sup = scene.object(o.on)
            if abs(dx) > sup.size[0] / 2 or abs(dy) > sup.size[1] / 2:
                raise SceneError(f"{src}: object {o.name!r}: its centre is not over {o.on!r} (offset {list(o.offset)})")
        p = placed[o.name]
        x, y, _ = p.position
        if rects_overlap(body, ((x, y), o.size[:2], p.yaw)):
            raise SceneError(f"{src}: object {o.name!r}: at ({x:.3f}, {y:.3f}) it is inside the robot's body")
        c, s_ = abs(math.cos(p.yaw)), abs(math.sin(p.yaw))
        round_ = o.shape == "cylinder"
        half = (o.size[0] / 2, o.size[1] / 2) if round_ else (o.size[0] / 2 * c + o.size[1] / 2 * s_, o.size[0] / 2 * s_ + o.size[1] / 2 * c)
        if any(abs((x, y)[i] - t.centre[i]) + half[i] > t.size[i] / 2 + OVERLAP_TOLERANCE for i in range(2)):
            raise SceneError(f"{src}: object {o.name!r}: pose ({x:.3f}, {y:.3f}) is off the table "
                             f"(its whole footprint, {2 * half[0]:.3f} x {2 * half[1]:.3f} m, must lie on it)")
    b = scene.box
    if any(abs(b.centre[i] - t.centre[i]) + b.outer_size[i] / 2 > t.size[i] / 2 for i in range(2)):
        raise SceneError(f"{src}: box: it does not stand on the table")
    box_rect = (b.centre, (b.outer_size[0], b.outer_size[1]), 0.0)
    rects = {o.name: ((placed[o.name].position[0], placed[o.name].position[1]), o.size[:2], placed[o.name].yaw) for o in scene.objects}
    for o in scene.objects:
        if rects_overlap(rects[o.name], box_rect):
            raise SceneError(f"{src}: object {o.name!r} overlaps the box")
    for i, a in enumerate(scene.objects):
        za = placed[a.name].position[2]
        for b_ in scene.objects[i + 1 :]:
            zb = placed[b_.name].position[2]
            if abs(za - zb) + OVERLAP_TOLERANCE >= (a.size[2] + b_.size[2]) / 2:
                continue  # one lies above the other
            if rects_overlap(rects[a.name], rects[b_.name]):
                raise SceneError(f"{src}: objects {a.name!r} and {b_.name!r} overlap")


def _robot_body(robot: RobotStart) -> tuple[tuple[float, float], tuple[float, float], float]:
    """The rectangle ``((cx, cy), (sx, sy), 0)`` that the robot's torso covers on the floor plan."""
    (x0, x1), (y0, y1) = _torso()[0]
    bx, by = robot.base
    return ((bx + (x0 + x1) / 2, by + (y0 + y1) / 2), (x1 - x0, y1 - y0), 0.0)


def _check_joints(robot: RobotStart, src: str) -> None:
    limits = _torso()[1]
    for side in ("right", "left"):
        q = getattr(robot, side)
        for k, (v, (lo, hi)) in enumerate(zip(q or (), limits[side]), start=1):
            if not lo <= v <= hi:
                raise SceneError(f"{src}: robot: {side!r} joint {k} is {v:g} rad, outside its range [{lo:g}, {hi:g}]")


@functools.lru_cache(maxsize=1)
def _torso() -> tuple[tuple[tuple[float, float], tuple[float, float]], dict[str, list[tuple[float, float]]]]:
    """From the robot's model file (data, read once): the x and y extent of the torso's own geoms around the
    base, and the range of each arm joint (``r_j1``..``r_j7``, ``l_j1``..)."""
    from robot_sim.arena import ROBOT_XML  # the path only; arena imports this module

    root = ElementTree.parse(ROBOT_XML).getroot()
    torso = next(b for b in root.iter("body") if b.get("name") == "torso")
    xs, ys = [], []
    for g in torso.findall("geom"):
        px, py, _ = (float(v) for v in g.get("pos", "0 0 0").split())
        size = [float(v) for v in g.get("size", "0").split()]
        hx, hy = (size[0], size[0]) if g.get("type") == "cylinder" else (size[0], size[1])
        xs += [px - hx, px + hx]
        ys += [py - hy, py + hy]
    ranges = {j.get("name"): tuple(float(v) for v in j.get("range").split()) for j in root.iter("joint") if j.get("name") and j.get("range")}
    limits = {side: [ranges[f"{side[0]}_j{k}"] for k in range(1, 8)] for side in ("right", "left")}
    return ((min(xs), max(xs)), (min(ys), max(ys))), limits  # type: ignore[return-value]


def _numbers(value: Any, n: int | tuple[int, ...], where: str, positive: bool = False) -> tuple[float, ...]:
    counts = (n,) if isinstance(n, int) else n
    if not isinstance(value, list) or len(value) not in counts:
        raise SceneError(f"{where} must be a list of {' or '.join(map(str, counts))} numbers, got {shown(value)}")
    try:
        return tuple(number(v, "every value", 0, MAX_COORDINATE, above=True) if positive else
                     number(v, "every value", -MAX_COORDINATE, MAX_COORDINATE) for v in value)
    except Invalid as e:
        raise SceneError(f"{where}: {e}") from None


def _number(value: Any, where: str) -> float:
    try:
        return number(value, "it", 0, MAX_COORDINATE, above=True)
    except Invalid as e:
        raise SceneError(f"{where}: {e}") from None


def _colour(value: Any, where: str) -> tuple[float, float, float, float]:
    if isinstance(value, str):
        h = value.lstrip("#")
        if len(h) != 6 or any(c not in "0123456789abcdefABCDEF" for c in h):
            raise SceneError(f"{where} must be '#rrggbb' or [r, g, b(, a)] in 0..1, got {shown(value)}")
        return (int(h[0:2], 16) / 255, int(h[2:4], 16) / 255, int(h[4:6], 16) / 255, 1.0)
    rgba = _numbers(value, (3, 4), where)
    if any(not 0 <= c <= 1 for c in rgba):
        raise SceneError(f"{where} must be in 0..1, got {shown(value)}")
    return (*rgba, 1.0) if len(rgba) == 3 else rgba  # type: ignore[return-value]


def _object(d: Any, where: str) -> SceneObject:
    if not isinstance(d, dict):
        raise SceneError(f"{where}: an object is a JSON object, got {shown(d)}")
    name = d.get("name")
    if not isinstance(name, str) or not name or not all(c.isalnum() or c == "_" for c in name):
        raise SceneError(f"{where}: 'name' must be a word of letters, digits and '_', got {shown(name)}")
    if name in RESERVED_NAMES:
        raise SceneError(f"{where}: the name {name!r} is reserved")
    where = f"{where} {name!r}"
    unknown = set(d) - {"name", "shape", "size", "mass", "colour", "color", "pose", "on", "offset"}
    if unknown:
        raise SceneError(f"{where}: unknown key(s) {', '.join(sorted(unknown))}")
    for key in ("size", "mass"):
        if key not in d:
            raise SceneError(f"{where}: '{key}' is missing")
    size = _numbers(d["size"], 3, f"{where}: 'size'", positive=True)
    shape = d.get("shape", "box")
    if shape not in SHAPES:
        raise SceneError(f"{where}: 'shape' must be one of {', '.join(map(repr, SHAPES))}, got {shown(shape)}")
    if shape == "cylinder" and abs(size[0] - size[1]) > 1e-9:
        raise SceneError(f"{where}: a cylinder's 'size' is [diameter, diameter, height], got {list(size)}")
    if min(size) < MIN_SIZE:
        raise SceneError(f"{where}: 'size' {list(size)}: every extent must be at least {MIN_SIZE} m")
    try:
        mass = number(d["mass"], "'mass'", MIN_MASS, MAX_MASS)
    except Invalid as e:
        raise SceneError(f"{where}: {e} kg") from None
    colour = _colour(d.get("colour", d.get("color", [0.6, 0.6, 0.6])), f"{where}: 'colour'")
    on = d.get("on")
    if on is not None and not isinstance(on, str):
        raise SceneError(f"{where}: 'on' must be an object's name, got {shown(on)}")
    if on == name:
        raise SceneError(f"{where}: it cannot lie on itself")
    pose = None
    if "pose" in d:
        if on is not None:
            raise SceneError(f"{where}: give either 'pose' or 'on' (use 'offset' to shift it on its support)")
        p = _numbers(d["pose"], (2, 3), f"{where}: 'pose'")
        pose = (p[0], p[1], p[2] if len(p) == 3 else 0.0)
    elif on is None:
        raise SceneError(f"{where}: give 'pose' [x, y(, yaw_deg)] or 'on': another object")
    if "offset" in d and on is None:
        raise SceneError(f"{where}: 'offset' needs 'on'")
    o = _numbers(d.get("offset", [0, 0]), (2, 3), f"{where}: 'offset'")
    offset = (o[0], o[1], o[2] if len(o) == 3 else 0.0)
    return SceneObject(name=name, size=size, mass=mass, colour=colour, pose=pose, on=on, offset=offset, shape=shape)  # type: ignore[arg-type]


def _section(d: Any, where: str, keys: tuple[str, ...]) -> dict:
    """``d`` checked to be a JSON object with no key but ``keys`` (a section of the scene: table, box, robot)."""
    expected = ", ".join(map(repr, keys))
    if not isinstance(d, dict):
        raise SceneError(f"{where}: expected an object with {expected}, got {shown(d)}")
    unknown = set(d) - set(keys)
    if unknown:
        raise SceneError(f"{where}: unknown key(s) {', '.join(sorted(unknown))} (expected {expected})")
    return d


def _table(d: Any, where: str) -> Table:
    d, t = _section(d, where, ("centre", "size", "height")), Table()
    return Table(
        centre=_numbers(d.get("centre", list(t.centre)), 2, f"{where}: 'centre'"),  # type: ignore[arg-type]
        size=_numbers(d.get("size", list(t.size)), 2, f"{where}: 'size'", positive=True),  # type: ignore[arg-type]
        height=_number(d.get("height", t.height), f"{where}: 'height'"),
    )


def _box(d: Any, where: str) -> Box:
    d, b = _section(d, where, ("centre", "inner_size", "height", "wall")), Box()
    return Box(
        centre=_numbers(d.get("centre", list(b.centre)), 2, f"{where}: 'centre'"),  # type: ignore[arg-type]
        inner_size=_numbers(d.get("inner_size", list(b.inner_size)), 2, f"{where}: 'inner_size'", positive=True),  # type: ignore[arg-type]
        height=_number(d.get("height", b.height), f"{where}: 'height'"),
        wall=_number(d.get("wall", b.wall), f"{where}: 'wall'"),
    )


def _robot(d: Any, where: str) -> RobotStart:
    d = _section(d, where, ("base", "right", "left"))
    return RobotStart(
        base=_numbers(d.get("base", [0, 0]), 2, f"{where}: 'base'"),  # type: ignore[arg-type]
        right=_numbers(d["right"], 7, f"{where}: 'right'") if "right" in d else None,
        left=_numbers(d["left"], 7, f"{where}: 'left'") if "left" in d else None,
    )
