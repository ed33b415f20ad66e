"""The simulated world: the robot's model with the table arena, a task's fixtures and the scene's objects, compiled.

The world is built by :mod:`robot_sim.arena` (where the collision bits are documented); this module compiles
it and keeps its simulation state.
"""

from __future__ import annotations

import typing
from dataclasses import dataclass

import mujoco
import numpy as np

from robot_sim import arena, container
from robot_sim.arena import ROBOT_XML  # noqa: F401  (where the robot's model file is, for its users)
from robot_sim.arm import PARK, SIDES, ArmIndex, arm_index, key_id
from robot_sim.scene import Scene, SceneError


def build_spec(scene: Scene, fixtures: typing.Iterable[arena.Fixture] = ()) -> mujoco.MjSpec:
    """The robot with the table arena attached, then ``fixtures`` (a task's static bodies, such as the
    clean-up's box), then the scene's objects as free bodies.

    Raises:
        SceneError: for an object named like a body, geom or joint of the robot, the arena or a fixture (``torso``).
    """
    spec = arena.robot_spec(scene.robot.base)
    arena.attach(spec, arena.table_arena(scene.table))
    for fixture in fixtures:
        fixture(spec, scene)
    taken = {e.name for e in (*spec.bodies, *spec.geoms, *spec.joints)}
    for name, place in scene.placements().items():
        if name in taken:
            raise SceneError(f"{scene.source}: object {name!r}: the name is taken by the robot or the world's fixtures; choose another")
        arena.add_free_object(spec, scene.object(name), place)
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
                 on_step: typing.Iterable[typing.Callable[[mujoco.MjModel, mujoco.MjData], None]] = (),
                 fixtures: typing.Iterable[arena.Fixture] = ()):
        """Build the model (:func:`build_spec`, with a task's ``fixtures``), put the arms in their start
        posture (the robot's ``park`` keyframe, fingers half open, unless the scene gives one) and let the
        objects settle for ``settle`` s (observed by ``on_step`` already)."""
        self.scene = scene
        self.on_step = list(on_step)
        self.model = build_spec(scene, fixtures).compile()
        self.data = mujoco.MjData(self.model)
        self._resting: set[str] = set()  # the last judgement of objects_in_box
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

    def still(self, name: str) -> bool:
        """Whether object ``name`` is at rest (:func:`robot_sim.container.still`)."""
        return container.still(self.model, self.data, self.body(name))

    def in_box(self, name: str) -> bool:
        """Whether object ``name`` rests in the box (:mod:`robot_sim.container`'s judgement, on ground truth)."""
        return name in self.objects_in_box()

    def objects_in_box(self) -> list[str]:
        """The scene's objects now resting in the box, in scene order (an object that moves keeps the
        judgement it had when last still, while it stays inside the walls and supported)."""
        inside = {}
        for o in self.scene.objects:
            b = self.body(o.name)
            corners = container.footprint(self.data.xpos[b], self.data.xmat[b].reshape(3, 3), np.array(o.size), o.shape)
            inside[o.name] = container.within_walls(self.scene.box, corners)
        self._resting = container.resting(self.model, self.data, self.scene.box, inside, self._resting)
        return [n for n in self.scene.names if n in self._resting]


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
