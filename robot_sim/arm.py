"""Where each arm lives in the compiled model: joint, actuator, site and finger-pad indices."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

SIDES = ("right", "left")


def other_arm(side: str) -> str:
    """The arm that is not ``side``."""
    return SIDES[1 - SIDES.index(side)]
#: Joint names of one arm after its side prefix (``r_j1`` ... ``r_j7``).
JOINTS = tuple(f"j{i}" for i in range(1, 8))
#: Largest distance between the finger pads (m): each finger travels 0..0.105.
MAX_OPENING = 0.21
#: The robot's keyframes (``assets/robot.xml``): the ready posture, the IK's null-space target, and the park
#: posture, where the arms start and an idle arm waits.
READY, PARK = "ready", "park"


def key_id(model: mujoco.MjModel, name: str) -> int:
    """The id of keyframe ``name`` of the robot.

    Raises:
        KeyError: when the model has no such keyframe.
    """
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, name)
    if i < 0:
        raise KeyError(f"the robot model has no keyframe {name!r}")
    return i


@dataclass(frozen=True)
class ArmIndex:
    """Indices of one arm in an ``MjModel``.

    Attributes:
        side: ``right`` or ``left``.
        qpos, dofs, actuators: addresses of the 7 arm joints in qpos, qvel and ctrl.
        fingers: ctrl addresses of the two finger actuators; finger_qpos: their joint positions.
        site: the grip site between the finger pads.
        pads: the two finger-pad geoms.
        bodies: every body of the arm, hand and fingers.
        lower, upper: joint limits; rest: the ready posture (the IK's null-space target).
        park: where the arm starts and waits when idle, out of the other arm's way.
    """

    side: str
    qpos: np.ndarray
    dofs: np.ndarray
    actuators: np.ndarray
    fingers: np.ndarray
    finger_qpos: np.ndarray
    site: int
    pads: tuple[int, int]
    bodies: frozenset[int]
    lower: np.ndarray
    upper: np.ndarray
    rest: np.ndarray
    park: np.ndarray


def arm_index(model: mujoco.MjModel, side: str) -> ArmIndex:
    """The indices of the ``right`` or ``left`` arm.

    Raises:
        ValueError: for another side.
    """
    if side not in SIDES:
        raise ValueError(f"no arm {side!r} (have {', '.join(SIDES)})")
    p = side[0] + "_"

    def jid(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, p + name)

    def aid(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, p + name)

    joints = [jid(n) for n in JOINTS]
    fingers = [jid("finger_l"), jid("finger_r")]
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, p + "shoulder")
    bodies = {root}
    for b in range(model.nbody):  # bodies are numbered after their parents
        if model.body_parentid[b] in bodies:
            bodies.add(b)
    qpos = model.jnt_qposadr[joints]
    return ArmIndex(
        side=side,
        qpos=qpos.copy(),
        dofs=model.jnt_dofadr[joints].copy(),
        actuators=np.array([aid(n) for n in JOINTS]),
        fingers=np.array([aid("finger_l"), aid("finger_r")]),
        finger_qpos=model.jnt_qposadr[fingers].copy(),
        site=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, p + "grip"),
        pads=(
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, p + "pad_l"),
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, p + "pad_r"),
        ),
        bodies=frozenset(bodies),
        lower=model.jnt_range[joints, 0].copy(),
        upper=model.jnt_range[joints, 1].copy(),
        rest=model.key_qpos[key_id(model, READY)][qpos].copy(),
        park=model.key_qpos[key_id(model, PARK)][qpos].copy(),
    )
