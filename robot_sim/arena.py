"""Task-neutral world building, dm_control style: the robot's model with an arena attached and free objects added.

The robot is ``assets/robot.xml``; the arena it stands in is ``assets/arena.xml`` (floor, lights, a table
and a view camera), attached to the robot's model with the table placed and sized from the scene. A task
adds its own fixtures as a :data:`Fixture` (the clean-up task's box: :mod:`tasks.cleanup.arena`), then the
scene's objects are added as free bodies. :class:`robot_sim.world.World` compiles the result.

Collision bits. Two geoms collide when the contype of either shares a bit with the conaffinity of the
other; each geom's contype is its own bit, its conaffinity the bits of what it collides with:

======================  =======  ==============================================  =============
geoms                   contype  collide with                                    conaffinity
======================  =======  ==============================================  =============
fixtures (floor,        1        objects, hands                                  2|16|32 = 50
table, a task's)
objects                 2        fixtures, objects, hands                        1|2|16|32 = 51
right arm's links       4        the left arm's links and hand                   8|32 = 40
left arm's links        8        the right arm's links and hand                  4|16 = 20
right hand (palm, pads) 16       fixtures, objects, the left arm                 1|2|8|32 = 43
left hand               32       fixtures, objects, the right arm                1|2|4|16 = 23
torso, head             0        nothing                                         0
======================  =======  ==============================================  =============

So an arm never collides with itself and the two arms collide with each other, but the links (shoulder,
upper arm, forearm, wrist) pass through objects, the table and the fixtures: the motion keeps only the hand
clear of them (with links colliding with objects too, forearms knock objects over and stall on the box
rim). The robot's bits are in ``assets/robot.xml``, the arena's in ``assets/arena.xml``.
"""

from __future__ import annotations

import pathlib
import typing

import mujoco
import numpy as np

from robot_sim.scene import Placement, Scene, SceneObject, Table

ASSETS = pathlib.Path(__file__).parent / "assets"
ROBOT_XML = ASSETS / "robot.xml"
ARENA_XML = ASSETS / "arena.xml"
FIXTURE_CONTYPE, FIXTURE_CONAFFINITY = 1, 50
OBJECT_CONTYPE, OBJECT_CONAFFINITY = 2, 51
#: Objects slide a little less than the finger pads (1.5) grip.
OBJECT_FRICTION = (1.0, 0.005, 0.0001)
#: The legs stand this far (m) in from the table's edges; half their side (m).
LEG_INSET, LEG_HALF = 0.04, 0.025
#: What a task adds to the world before the objects: static bodies built into the spec (the robot's and the
#: arena's already in it), from the scene.
Fixture = typing.Callable[[mujoco.MjSpec, Scene], None]


def robot_spec(base: tuple[float, float]) -> mujoco.MjSpec:
    """The robot's model with its torso at ``base`` (x, y) on the floor."""
    spec = mujoco.MjSpec.from_file(str(ROBOT_XML))
    spec.body("torso").pos = [base[0], base[1], 0.0]
    return spec


def table_arena(table: Table) -> mujoco.MjSpec:
    """``assets/arena.xml`` with its table placed and sized as ``table`` says, the view camera aimed at it."""
    arena = mujoco.MjSpec.from_file(str(ARENA_XML))
    (cx, cy), (sx, sy), h = table.centre, table.size, table.height
    arena.body("table").pos = [cx, cy, h]
    arena.geom("table_top").size = [sx / 2, sy / 2, 0.02]
    corners = [(i, j) for i in (-1, 1) for j in (-1, 1)]
    for k, (i, j) in enumerate(corners, start=1):
        leg = arena.geom(f"table_leg_{k}")
        leg.pos = [i * (sx / 2 - LEG_INSET), j * (sy / 2 - LEG_INSET), -h / 2]
        leg.size = [LEG_HALF, LEG_HALF, h / 2 - 0.02]
    view_pos = np.array([cx + 0.95, cy - 0.85, h + 0.75])
    view_target = np.array([cx - 0.15, cy - 0.1, h + 0.15])
    cam = arena.camera("overview")
    cam.pos = view_pos
    cam.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
    cam.alt.xyaxes = _look_at(view_pos, view_target)
    return arena


def attach(spec: mujoco.MjSpec, child: mujoco.MjSpec) -> None:
    """Attach ``child`` (an arena, a fixture) to the world of ``spec``, its names kept as they are.

    MuJoCo warns about an empty prefix (and writes ``MUJOCO_LOG.TXT``), so the child is attached under a
    prefix that is then taken off again; a name the two share fails when the model compiles.
    """
    prefix = f"{child.modelname or 'child'}/"
    spec.attach(child, frame=spec.worldbody.add_frame(), prefix=prefix)
    for e in (*spec.bodies, *spec.geoms, *spec.joints, *spec.sites, *spec.cameras, *spec.lights):
        if e.name.startswith(prefix):
            e.name = e.name[len(prefix):]


def add_static_box(body: mujoco.MjsBody, name: str, pos, half, rgba) -> None:
    """A fixture's box geom (``half`` extents) on ``body``, colliding as a fixture does."""
    body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, pos=list(pos), size=list(half), rgba=list(rgba),
                  contype=FIXTURE_CONTYPE, conaffinity=FIXTURE_CONAFFINITY)


def add_free_object(spec: mujoco.MjSpec, obj: SceneObject, place: Placement) -> None:
    """``obj`` as a free body at ``place``: one geom (a box or an upright cylinder) named like the object."""
    body = spec.worldbody.add_body(name=obj.name, pos=list(place.position), quat=[np.cos(place.yaw / 2), 0, 0, np.sin(place.yaw / 2)])
    body.add_freejoint(name=obj.name)
    if obj.shape == "cylinder":
        kind, size = mujoco.mjtGeom.mjGEOM_CYLINDER, [obj.size[0] / 2, obj.size[2] / 2, 0]
    else:
        kind, size = mujoco.mjtGeom.mjGEOM_BOX, [s / 2 for s in obj.size]
    body.add_geom(name=obj.name, type=kind, size=size, mass=obj.mass, rgba=list(obj.colour),
                  friction=list(OBJECT_FRICTION), contype=OBJECT_CONTYPE, conaffinity=OBJECT_CONAFFINITY)


def _look_at(pos: np.ndarray, target: np.ndarray) -> list[float]:
    """``xyaxes`` of a camera at ``pos`` looking at ``target`` with world z up."""
    forward = (target - pos) / np.linalg.norm(target - pos)
    x = np.cross(forward, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return [*x, *np.cross(x, forward)]
