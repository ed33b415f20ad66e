"""One judgement of "in the box", used by the drop (what the robot sees) and by the mission (ground truth).

An object is in the box when it rests inside the box's inner walls: its footprint lies within them (a
wall's thickness of slack, so that one leaning against a wall counts), and it is supported by the box
bottom or, through contacts, by objects that are in the box themselves (a pile may rise above the rim).
The judgement changes when the object is still: one sliding off a pile or tipping over a rim is not in
the box yet, whatever its position says at that instant, and one that was in the box and is rocking after
a knock stays in while it is inside the walls and supported.
"""

from __future__ import annotations

import typing

import mujoco
import numpy as np

from robot_sim.scene import Box

#: An object moving faster than this (m/s of its origin) or turning faster than this (rad/s) is not still.
REST_SPEED, REST_SPIN = 0.01, 0.2
#: Sample points on a cylinder's rim for its footprint.
_RIM = np.linspace(0, 2 * np.pi, 12, endpoint=False)


def footprint(position: np.ndarray, rot: np.ndarray, size: np.ndarray, shape: str) -> np.ndarray:
    """The (x, y) of the corners of an object's outline (a box's 8 corners, points on a cylinder's rims)."""
    half = np.asarray(size, float) / 2
    if shape == "cylinder":
        ring = np.stack([half[0] * np.cos(_RIM), half[0] * np.sin(_RIM)], axis=1)
        local = np.concatenate([np.c_[ring, np.full(len(ring), z)] for z in (-half[2], half[2])])
    else:
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    return (position + local @ np.asarray(rot).T)[:, :2]


def within_walls(box: Box, corners: np.ndarray) -> bool:
    """Whether every corner lies within the inner walls, up to one wall's thickness."""
    d = np.abs(corners - np.asarray(box.centre))
    limit = np.asarray(box.inner_size) / 2 + box.wall
    return bool(np.all(d <= limit))


def still(model: mujoco.MjModel, data: mujoco.MjData, body: int) -> bool:
    """Whether body ``body`` moves slower than :data:`REST_SPEED` and turns slower than :data:`REST_SPIN`."""
    velocity = np.zeros(6)  # (angular, linear), in the world frame, at the body's origin
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, velocity, 0)
    return bool(np.linalg.norm(velocity[3:]) < REST_SPEED and np.linalg.norm(velocity[:3]) < REST_SPIN)


def touching(model: mujoco.MjModel, data: mujoco.MjData) -> dict[int, set[int]]:
    """Body -> the bodies it is in contact with now."""
    out: dict[int, set[int]] = {}
    for g1, g2 in data.contact.geom[: data.ncon]:
        b1, b2 = int(model.geom_bodyid[g1]), int(model.geom_bodyid[g2])
        out.setdefault(b1, set()).add(b2)
        out.setdefault(b2, set()).add(b1)
    return out


def resting(model: mujoco.MjModel, data: mujoco.MjData, box: Box, inside: typing.Mapping[str, bool],
            was: typing.Collection[str] = ()) -> set[str]:
    """The objects (of ``inside``: name -> footprint within the walls) that rest in the box: inside, still
    or resting before (``was``: the last judgement), and supported by the box bottom or by objects resting in
    the box, through contacts."""
    box_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "box")
    contacts = touching(model, data)
    body = {name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) for name in inside}
    candidates = {name for name, ok in inside.items() if ok and (name in was or still(model, data, body[name]))}
    rest = {n for n in candidates if box_body in contacts.get(body[n], ())}
    grew = True
    while grew:  # a pile: supported by what is supported
        grew = False
        held = {body[n] for n in rest}
        for n in candidates - rest:
            if contacts.get(body[n], set()) & held:
                rest.add(n)
                grew = True
    return rest
