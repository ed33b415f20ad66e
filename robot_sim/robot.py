"""The robot in its world: arm controllers, head camera, touch, and the control clock."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from robot_sim import reach
from robot_sim.arm import SIDES
from robot_sim.control import ArmController
from robot_sim.geometry import Rect, rect_distance, rects_overlap
from robot_sim.perception import HeadCamera, Observation
from robot_sim.world import World

#: Control ticks per second: IK and skill decisions run at this rate, physics at 1 / timestep (1 kHz).
CONTROL_RATE = 50.0
#: A contact normal within 45 degrees of vertical means one body lies on the other.
ON_TOP_COS = 0.7
#: Objects whose footprint lies within this horizontal distance (m) count as obstacles of a lift.
NEIGHBOURHOOD = 0.25


def _footprint(obs: Observation) -> Rect:
    """The footprint on the table of what the camera sees (``obs`` visible)."""
    return (float(obs.position[0]), float(obs.position[1])), (float(obs.size[0]), float(obs.size[1])), float(obs.yaw)


@dataclass(frozen=True)
class Grasp:
    """An object held by one hand.

    Attributes:
        object: its name.
        depth: how far (m) the grip site sits above its bottom.
        height: its height (m).
        origin: where the grip site was when the hand closed on it (to put it back).
        size, shape: its extents and shape as the camera saw them.
        yaw_offset: its yaw minus the gripper's (rad), fixed while it is held.
        width: the width the fingers closed on (m).
    """

    object: str
    depth: float
    height: float
    origin: np.ndarray
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shape: str = "box"
    yaw_offset: float = 0.0
    width: float = 0.0


class Robot:
    """What skills may use: the arms, the head camera, touch (contacts) and the box fixture.

    Args:
        world: the simulation; the robot reads ground truth only through the camera and contacts.
        control_rate: control ticks per simulated second.
        camera: the perception to use (default: the head camera with its default threshold).

    Attributes:
        arms: an :class:`ArmController` per side.
        held: hand -> what it holds (set by lift, cleared by drop or a slip).
        dropped: objects released into the box, in order.
        placed: where dropped objects lie in the box: (centre xy, half extents xy, top z) each.
    """

    def __init__(self, world: World, control_rate: float = CONTROL_RATE, camera: HeadCamera | None = None):
        self.world = world
        self.model, self.data = world.model, world.data
        self.arms = {side: ArmController(self.model, self.data, world.arms[side]) for side in SIDES}
        self.camera = camera or HeadCamera(self.model)
        self.steps_per_tick = max(1, round(1.0 / (control_rate * self.model.opt.timestep)))
        self.held: dict[str, Grasp] = {}
        self.dropped: list[str] = []
        self.placed: list[tuple[np.ndarray, np.ndarray, float]] = []
        self._homing: set[str] = set()
        self._parked: dict[str, tuple[Rect, float]] = {}
        self._robot_bodies = frozenset().union(*(a.bodies for a in world.arms.values()))
        self._shoulders = {s: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, s[0] + "_shoulder") for s in SIDES}

    @property
    def time(self) -> float:
        return self.world.time

    @property
    def tick_period(self) -> float:
        """Simulated seconds per control tick."""
        return self.steps_per_tick * self.model.opt.timestep

    def tick(self) -> None:
        """One control tick: every arm's IK and servo targets, then the physics steps of one tick."""
        for arm in self.arms.values():
            arm.update()
        self.world.step(self.steps_per_tick)

    def send_home(self, hand: str, poses: list[tuple[np.ndarray, np.ndarray]]) -> None:
        """Move ``hand`` through the via-points ``poses`` (position, rotation; ending at its park posture), out
        of the other arm's way."""
        self.arms[hand].move_along(poses)
        self._homing.add(hand)

    def going_home(self, hand: str) -> bool:
        """Whether ``hand`` is still on the way that :meth:`send_home` gave it (the arms collide: a skill of
        the other arm waits until it is home)."""
        if hand in self._homing and self.arms[hand].move_done():
            self._homing.discard(hand)
        return hand in self._homing

    def look(self, name: str) -> Observation:
        """What the head camera sees of ``name``; an object that does not exist is simply not seen."""
        try:
            return self.camera.observe(self.data, name)
        except KeyError:
            return Observation(name, 0.0, False)

    def mass_of(self, name: str) -> float:
        """The mass (kg) of object ``name`` from the robot's object models (what a pose estimator matches the
        camera's view against), 0 for an unknown name."""
        body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        return float(self.model.body_mass[body]) if body >= 0 else 0.0

    def obstacle_top(self, position: np.ndarray, exclude: str = "", radius: float = NEIGHBOURHOOD) -> float:
        """The highest top (z) of what the camera sees within ``radius`` of ``position`` (not ``exclude``),
        the table's height when nothing is there. Distances are to the footprint, not the centre: a long
        object's end may be near though its centre is not."""
        return max([self.world.scene.table.height,
                    *(top for _, rect, top in self._seen(exclude) if rect_distance(position, rect) < radius)])

    def top_under(self, rect, exclude: str = "") -> float:
        """The highest top (z) of what the camera sees whose footprint overlaps ``rect`` (``((x, y), (sx,
        sy), yaw)``), the table's height when nothing does."""
        return self.highest_under(rect, exclude)[0]

    def highest_under(self, rect, exclude: str = "") -> tuple[float, str | None]:
        """The highest top (z) of what the camera sees whose footprint overlaps ``rect``, and whose it is;
        the table's height and None when nothing does."""
        top, which = self.world.scene.table.height, None
        for name, seen, z in self._seen(exclude):
            if z > top and rects_overlap(rect, seen):
                top, which = z, name
        return top, which

    def _seen(self, exclude: str):
        """Each object the camera sees that no hand holds (not ``exclude``): its name, footprint and top (z)."""
        for name in self.world.scene.names:
            if name == exclude or self.holder(name) is not None:
                continue
            obs = self.look(name)
            if obs.visible:
                yield name, _footprint(obs), float(obs.position[2] + obs.size[2] / 2)

    def parked_hand(self, side: str) -> tuple[Rect, float]:
        """Where hand ``side`` is at its park posture: its outline on the table and its lowest point
        (:func:`robot_sim.reach.parked_hand`). What is put under a parked hand must stay lower, or the hand
        meets it on its way home."""
        if side not in self._parked:
            arm = self.arms[side]
            self._parked[side] = reach.parked_hand(self.model, arm.scratch, arm.arm)
        return self._parked[side]

    def _geom(self, name: str) -> int:
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, name)

    def _contacts(self, geom: int) -> list[tuple[int, np.ndarray]]:
        """(other geom, normal pointing from ``geom`` to it) for every contact of ``geom``."""
        n = self.data.ncon
        if n == 0:
            return []
        pairs = self.data.contact.geom[:n]
        first, second = pairs[:, 0] == geom, pairs[:, 1] == geom
        if not (first.any() or second.any()):
            return []
        normals = self.data.contact.frame[:n, :3]
        return [(int(g), nrm) for g, nrm in zip(pairs[first, 1], normals[first])] + [
            (int(g), -nrm) for g, nrm in zip(pairs[second, 0], normals[second])
        ]

    def pads_touching(self, hand: str, name: str) -> tuple[bool, bool]:
        """Whether each finger pad of ``hand`` touches object ``name``."""
        others = {g for g, _ in self._contacts(self._geom(name))}
        pads = self.world.arms[hand].pads
        return pads[0] in others, pads[1] in others

    def holding(self, hand: str, name: str) -> bool:
        """A friction grasp counts only while both pads touch the object."""
        return all(self.pads_touching(hand, name))

    def on_top_of(self, name: str) -> list[str]:
        """Free objects lying on ``name`` (a contact whose normal points up from it), by name."""
        above = []
        for g, normal in self._contacts(self._geom(name)):
            body = int(self.model.geom_bodyid[g])
            if body in self._robot_bodies or normal[2] < ON_TOP_COS:
                continue
            if self.model.body_jntnum[body] and self.model.jnt_type[self.model.body_jntadr[body]] == mujoco.mjtJoint.mjJNT_FREE:
                above.append(self.model.body(body).name)
        return sorted(set(above))

    def supported(self, name: str) -> bool:
        """Whether ``name`` touches anything but the robot (it still rests on something)."""
        return any(int(self.model.geom_bodyid[g]) not in self._robot_bodies for g, _ in self._contacts(self._geom(name)))

    def holder(self, name: str) -> str | None:
        """The hand holding ``name``, or None."""
        return next((h for h, g in self.held.items() if g.object == name), None)

    def free_hands(self) -> list[str]:
        return [s for s in SIDES if s not in self.held]

    def closest_hands(self, position: np.ndarray) -> list[str]:
        """Free hands ordered by the reach from the shoulder to ``position`` and on to the box."""
        box = np.array([*self.world.scene.box.centre, self.world.scene.table.height])

        def cost(side: str) -> float:
            shoulder = self.data.xpos[self._shoulders[side]]
            return float(np.linalg.norm(position[:2] - shoulder[:2]) + np.linalg.norm(box[:2] - shoulder[:2]))

        return sorted(self.free_hands(), key=cost)
