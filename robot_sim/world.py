"""The simulated world: the robot MJCF plus a table, an open box and the scene's objects, built with MjSpec."""

from __future__ import annotations

import pathlib
import typing
from dataclasses import dataclass

import mujoco
import numpy as np

from robot_sim import container
from robot_sim.arm import PARK, SIDES, ArmIndex, arm_index, key_id
from robot_sim.scene import Scene, SceneError

ROBOT_XML = pathlib.Path(__file__).parent / "assets" / "robot.xml"
#: Collision bits. Two geoms collide when the contype of either shares a bit with the conaffinity of the
#: other; each geom's contype is its own bit, its conaffinity the bits of what it collides with:
#:
#: ======================  =======  ==============================================  =============
#: geoms                   contype  collide with                                    conaffinity
#: ======================  =======  ==============================================  =============
#: fixtures (floor,        1        objects, hands                                  2|16|32 = 50
#: table, box)
#: objects                 2        fixtures, objects, hands                        1|2|16|32 = 51
#: right arm's links       4        the left arm's links and hand                   8|32 = 40
#: left arm's links        8        the right arm's links and hand                  4|16 = 20
#: right hand (palm, pads) 16       fixtures, objects, the left arm                 1|2|8|32 = 43
#: left hand               32       fixtures, objects, the right arm                1|2|4|16 = 23
#: torso, head             0        nothing                                         0
#: ======================  =======  ==============================================  =============
#:
#: So an arm never collides with itself and the two arms collide with each other, but the links (shoulder,
#: upper arm, forearm, wrist) pass through objects, the table and the box: the motion keeps only the hand
#: clear of them (with links colliding with objects too, forearms knock objects over and stall on the box
#: rim). The robot's bits are in ``assets/robot.xml``.
FIXTURE_CONTYPE, FIXTURE_CONAFFINITY = 1, 50
OBJECT_CONTYPE, OBJECT_CONAFFINITY = 2, 51
#: Objects slide a little less than the finger pads (1.5) grip.
OBJECT_FRICTION = (1.0, 0.005, 0.0001)


def _look_at(pos: np.ndarray, target: np.ndarray) -> list[float]:
    """``xyaxes`` of a camera at ``pos`` looking at ``target`` with world z up."""
    forward = (target - pos) / np.linalg.norm(target - pos)
    x = np.cross(forward, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return [*x, *np.cross(x, forward)]


def build_spec(scene: Scene) -> mujoco.MjSpec:
    """The robot with the scene added: floor, table, box (static) and objects (free boxes and cylinders), plus a view camera.

    Raises:
        SceneError: for an object named like a body, geom or joint of the robot or the fixtures (``torso``).
    """
    spec = mujoco.MjSpec.from_file(str(ROBOT_XML))
    spec.body("torso").pos = [scene.robot.base[0], scene.robot.base[1], 0.0]
    world = spec.worldbody
    box_geom = mujoco.mjtGeom.mjGEOM_BOX

    def static(body, name, pos, half, rgba):
        body.add_geom(name=name, type=box_geom, pos=pos, size=half, rgba=rgba, contype=FIXTURE_CONTYPE, conaffinity=FIXTURE_CONAFFINITY)

    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3, 3, 0.1], rgba=[0.82, 0.84, 0.86, 1],
                   contype=FIXTURE_CONTYPE, conaffinity=FIXTURE_CONAFFINITY)
    t = scene.table
    table = world.add_body(name="table", pos=[t.centre[0], t.centre[1], t.height])
    static(table, "table_top", [0, 0, -0.02], [t.size[0] / 2, t.size[1] / 2, 0.02], [0.62, 0.48, 0.34, 1])
    for sx in (-1, 1):
        for sy in (-1, 1):
            table.add_geom(type=box_geom, pos=[sx * (t.size[0] / 2 - 0.04), sy * (t.size[1] / 2 - 0.04), -t.height / 2],
                           size=[0.025, 0.025, t.height / 2 - 0.02], rgba=[0.45, 0.35, 0.25, 1], contype=0, conaffinity=0)

    b = scene.box
    box = world.add_body(name="box", pos=[b.centre[0], b.centre[1], t.height])
    (ix, iy), w, h = (s / 2 for s in b.inner_size), b.wall / 2, b.height / 2
    brown = [0.55, 0.4, 0.25, 1]
    static(box, "box_bottom", [0, 0, w], [ix + 2 * w, iy + 2 * w, w], brown)
    static(box, "box_front", [-(ix + w), 0, h], [w, iy + 2 * w, h], brown)
    static(box, "box_back", [ix + w, 0, h], [w, iy + 2 * w, h], brown)
    static(box, "box_left", [0, iy + w, h], [ix, w, h], brown)
    static(box, "box_right", [0, -(iy + w), h], [ix, w, h], brown)

    taken = {e.name for e in (*spec.bodies, *spec.geoms, *spec.joints)}
    for name, place in scene.placements().items():
        if name in taken:
            raise SceneError(f"{scene.source}: object {name!r}: the name is taken by the robot or the world's fixtures; choose another")
        o = scene.object(name)
        body = world.add_body(name=name, pos=list(place.position), quat=[np.cos(place.yaw / 2), 0, 0, np.sin(place.yaw / 2)])
        body.add_freejoint(name=name)
        if o.shape == "cylinder":
            kind, size = mujoco.mjtGeom.mjGEOM_CYLINDER, [o.size[0] / 2, o.size[2] / 2, 0]
        else:
            kind, size = box_geom, [s / 2 for s in o.size]
        body.add_geom(name=name, type=kind, size=size, mass=o.mass, rgba=list(o.colour),
                      friction=list(OBJECT_FRICTION), contype=OBJECT_CONTYPE, conaffinity=OBJECT_CONAFFINITY)

    view_pos = np.array([t.centre[0] + 0.95, t.centre[1] - 0.85, t.height + 0.75])
    view_target = np.array([t.centre[0] - 0.15, t.centre[1] - 0.1, t.height + 0.15])
    cam = world.add_camera(name="overview", pos=view_pos, fovy=50)
    cam.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
    cam.alt.xyaxes = _look_at(view_pos, view_target)
    return spec


class World:
    """A compiled scene with its simulation state.

    Ground truth lives here (object positions, what lies in the box) for tests and reports; skills see the
    world through :mod:`robot_sim.perception` and contacts only.

    Attributes:
        scene: the description it was built from.
        model, data: the MuJoCo model and state.
        arms: the indices of the ``right`` and ``left`` arm.
        on_step: called with the model and data after every physics step (not every control tick), e.g. a
            :class:`PenetrationMonitor`; while it is empty, :meth:`step` costs one ``mj_step`` call.
    """

    def __init__(self, scene: Scene, settle: float = 0.3,
                 on_step: typing.Iterable[typing.Callable[[mujoco.MjModel, mujoco.MjData], None]] = ()):
        """Build the model, put the arms in their start posture (the robot's ``park`` keyframe, fingers half
        open, unless the scene gives one) and let the objects settle for ``settle`` s (observed by
        ``on_step`` already)."""
        self.scene = scene
        self.on_step = list(on_step)
        self.model = build_spec(scene).compile()
        self.data = mujoco.MjData(self.model)
        self.arms: dict[str, ArmIndex] = {side: arm_index(self.model, side) for side in SIDES}
        mujoco.mj_resetDataKeyframe(self.model, self.data, key_id(self.model, PARK))  # the objects as placed
        for side, arm in self.arms.items():
            start = getattr(scene.robot, side)
            if start is not None:
                q = np.clip(np.array(start), arm.lower, arm.upper)
                self.data.qpos[arm.qpos] = q
                self.data.ctrl[arm.actuators] = q
        mujoco.mj_forward(self.model, self.data)
        self.step(round(settle / self.model.opt.timestep))

    @property
    def time(self) -> float:
        """Simulated seconds since the start."""
        return float(self.data.time)

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` time steps with the current controls, calling :attr:`on_step` after each."""
        if not self.on_step:
            mujoco.mj_step(self.model, self.data, n)
            return
        for _ in range(n):
            mujoco.mj_step(self.model, self.data)
            for observe in self.on_step:
                observe(self.model, self.data)

    def body(self, name: str) -> int:
        """The body id of ``name``.

        Raises:
            KeyError: for an unknown body.
        """
        i = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if i < 0:
            raise KeyError(f"no body {name!r} in the world (objects: {', '.join(self.scene.names)})")
        return i

    def position(self, name: str) -> np.ndarray:
        """Ground-truth centre of body ``name``."""
        return self.data.xpos[self.body(name)].copy()

    def in_box(self, name: str) -> bool:
        """Whether object ``name`` rests in the box (:mod:`robot_sim.container`'s judgement, on ground truth)."""
        return name in self.objects_in_box()

    def objects_in_box(self) -> list[str]:
        """The scene's objects now resting in the box, in scene order."""
        inside = {}
        for o in self.scene.objects:
            b = self.body(o.name)
            corners = container.footprint(self.data.xpos[b], self.data.xmat[b].reshape(3, 3), np.array(o.size), o.shape)
            inside[o.name] = container.within_walls(self.scene.box, corners)
        rest = container.resting(self.model, self.data, self.scene.box, inside)
        return [n for n in self.scene.names if n in rest]


@dataclass(frozen=True)
class Penetration:
    """How deep two geoms overlapped (m), when (simulated s) and which (names, ``geom <id>`` when unnamed)."""

    depth: float
    time: float
    geoms: tuple[str, str]


class PenetrationMonitor:
    """A :attr:`World.on_step` observer: the deepest overlap (a contact's negative ``dist``) of each pair of
    geoms over every physics step it saw.

    Attributes:
        steps: how many physics steps it saw.
    """

    def __init__(self):
        self.steps = 0
        self._model: mujoco.MjModel | None = None
        self._deepest: dict[tuple[int, int], tuple[float, float]] = {}  # geom ids -> (depth, time)

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self._model = model
        self.steps += 1
        n = data.ncon
        if n == 0:
            return
        dist = data.contact.dist[:n]
        for k in np.flatnonzero(dist < 0):
            g1, g2 = data.contact.geom[k]
            pair = (int(min(g1, g2)), int(max(g1, g2)))
            if -dist[k] > self._deepest.get(pair, (0.0, 0.0))[0]:
                self._deepest[pair] = (-float(dist[k]), float(data.time))

    def pairs(self) -> list[Penetration]:
        """Every pair of geoms that overlapped, deepest first."""
        def name(g: int) -> str:
            return self._model.geom(g).name or f"geom {g}"

        found = [Penetration(d, t, (name(a), name(b))) for (a, b), (d, t) in self._deepest.items()]
        return sorted(found, key=lambda p: -p.depth)

    def worst(self) -> Penetration:
        """The deepest overlap seen (depth 0 when nothing overlapped)."""
        return next(iter(self.pairs()), Penetration(0.0, 0.0, ("", "")))
