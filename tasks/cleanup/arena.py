"""The clean-up arena: robot_sim's table arena with the task's open box on it, the box built here.

The box is the clean-up task's fixture, not the robot's: :func:`add_box` builds it into the world's MjSpec
(a bottom and four walls, static, colliding as fixtures do; see :mod:`robot_sim.arena`) from the scene's
``box``, and :func:`cleanup_world` is the clean-up world: ``robot_sim.world.World`` with that box.
:func:`in_box` is the drop's judgement of whether an object rests in it, as the robot knows it.
"""

from __future__ import annotations

import typing

import mujoco
import numpy as np

from robot_sim import container
from robot_sim.arena import add_static_box
from robot_sim.robot import Robot
from robot_sim.scene import Scene
from robot_sim.world import World

BOX_RGBA = (0.55, 0.4, 0.25, 1)


def add_box(spec: mujoco.MjSpec, scene: Scene) -> None:
    """The scene's open box (a :data:`robot_sim.arena.Fixture`): body ``box`` standing on the table, its
    bottom ``box_bottom`` and walls ``box_front``, ``box_back``, ``box_left``, ``box_right``."""
    b = scene.box
    body = spec.worldbody.add_body(name="box", pos=[b.centre[0], b.centre[1], scene.table.height])
    (ix, iy), w, h = (s / 2 for s in b.inner_size), b.wall / 2, b.height / 2
    add_static_box(body, "box_bottom", [0, 0, w], [ix + 2 * w, iy + 2 * w, w], BOX_RGBA)
    add_static_box(body, "box_front", [-(ix + w), 0, h], [w, iy + 2 * w, h], BOX_RGBA)
    add_static_box(body, "box_back", [ix + w, 0, h], [w, iy + 2 * w, h], BOX_RGBA)
    add_static_box(body, "box_left", [0, iy + w, h], [ix, w, h], BOX_RGBA)
    add_static_box(body, "box_right", [0, -(iy + w), h], [ix, w, h], BOX_RGBA)


def cleanup_world(scene: Scene, settle: float = 0.3, on_step: typing.Iterable[typing.Callable] = ()) -> World:
    """The clean-up world of ``scene``: the robot, the table arena, the box and the objects (see
    :class:`robot_sim.world.World` for ``settle`` and ``on_step``)."""
    return World(scene, settle=settle, on_step=on_step, fixtures=(add_box,))


def in_box(robot: Robot, name: str, released: tuple[np.ndarray, float, np.ndarray, str] | None = None) -> bool:
    """Whether ``name`` rests in the box, as the robot knows it: its footprint as the camera sees it (or,
    when the box walls hide it, as it was ``released``: centre, yaw, size, shape), and contacts with the
    box bottom or with what it dropped there (:mod:`robot_sim.container`)."""
    obs = robot.look(name)
    if obs.visible:
        centre, rot, size, shape = obs.position, obs.rotation, obs.size, obs.shape
    elif released is not None:
        centre, yaw, size, shape = released
        c, s = np.cos(yaw), np.sin(yaw)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    else:
        return False
    box = robot.world.scene.box
    inside = {n: True for n in robot.dropped if n != name}
    inside[name] = container.within_walls(box, container.footprint(np.asarray(centre), rot, np.asarray(size), shape))
    return name in container.resting(robot.model, robot.data, box, inside, was=set(robot.dropped) - {name})
