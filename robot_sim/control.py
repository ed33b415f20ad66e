"""Arm control: Cartesian straight-line moves tracked by differential IK, and the gripper.

The controller keeps a commanded joint posture and integrates IK steps towards a moving Cartesian reference
on a scratch ``MjData``; the joints' position servos follow the commanded posture.
"""

from __future__ import annotations

import typing
from dataclasses import dataclass

import mujoco
import numpy as np

from robot_sim import ik
from robot_sim.arm import MAX_OPENING, ArmIndex

#: Gripper pointing straight down, fingers closing along world y (a rotation of +90 deg about y).
TOP_DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
#: Default Cartesian speed (m/s) and turning rate (rad/s) of moves.
SPEED = 0.35
TURN_RATE = 2.0
#: Default speed (rad/s) of the fastest joint in a move to a posture.
JOINT_SPEED = 1.0


def top_down(yaw: float) -> np.ndarray:
    """Gripper orientation pointing down with the fingers closing along the horizontal direction ``yaw``."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ TOP_DOWN


@dataclass(frozen=True)
class Move:
    """A straight-line move of the grip site with a smooth (cubic) time profile.

    Attributes:
        turn: the rotation vector from ``start_quat`` to ``end_quat`` (computed once per move).
    """

    start_time: float
    duration: float
    start_pos: np.ndarray
    end_pos: np.ndarray
    start_quat: np.ndarray
    end_quat: np.ndarray
    turn: np.ndarray

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Reference position and rotation matrix at time ``t``."""
        s = np.clip((t - self.start_time) / self.duration, 0.0, 1.0)
        s = s * s * (3 - 2 * s)
        quat = self.start_quat.copy()
        mujoco.mju_quatIntegrate(quat, self.turn, s)  # slerp by integrating the relative rotation vector
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, quat)
        return self.start_pos + s * (self.end_pos - self.start_pos), rot.reshape(3, 3)

    def done(self, t: float) -> bool:
        return t >= self.start_time + self.duration


def _quat(rot: np.ndarray) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rot).ravel())
    return q


class ArmController:
    """Drives one arm: Cartesian moves of its grip site and the gripper opening.

    Args:
        model, data: the world; ``data.ctrl`` of the arm is written by :meth:`update`.
        arm: the arm's indices.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, arm: ArmIndex):
        self.model, self.data, self.arm = model, data, arm
        self.scratch = mujoco.MjData(model)
        self.q = data.qpos[arm.qpos].copy()
        self._move: Move | None = None
        self._joint_move: tuple[float, float, np.ndarray, np.ndarray] | None = None  # (start, duration, from, to)
        self._joint_path: list[np.ndarray] = []  # postures that follow it
        self._queue: list[tuple[np.ndarray, np.ndarray, float]] = []  # moves that follow this one
        self._hold_pos, self._hold_rot = self.commanded_pose()
        self.residual = 0.0  # of the last IK step; the start posture is exact
        self.payload = 0.0  # kg held in the hand (set by the skills), whose weight the servos are offset for
        self._stiffness = model.actuator_gainprm[arm.actuators, 0].copy()
        self._opening, self._opening_speed, self._ramped_at = self.opening_command(), None, data.time

    def commanded_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Grip-site position and rotation of the commanded posture."""
        return self.pose_of(self.q)

    def pose_of(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grip-site position and rotation of the arm at joint angles ``q`` (computed on the scratch data)."""
        ik.forward(self.model, self.scratch, self.arm, q)
        return self.scratch.site_xpos[self.arm.site].copy(), self.scratch.site_xmat[self.arm.site].reshape(3, 3).copy()

    def move_to(self, pos: np.ndarray, rot: np.ndarray, speed: float = SPEED) -> float:
        """Start a straight move from the current reference to ``pos``/``rot``; returns its duration (s)."""
        self._queue = []
        self._end_joint_move()
        return self._start(pos, rot, speed)

    def move_through_postures(self, postures: typing.Sequence[np.ndarray], speed: float = JOINT_SPEED) -> None:
        """Move the joints through ``postures`` in turn, along straight lines in joint space (smooth time
        profile, the fastest joint at ``speed`` rad/s), not through the IK: the arm takes exactly these
        postures and the ones between, as a planner that checked them expects."""
        self._queue, self._move = [], None
        self._joint_path = [np.clip(np.asarray(q, float), self.arm.lower, self.arm.upper) for q in postures]
        self._joint_speed = speed
        self._hold_pos, self._hold_rot = self.pose_of(self._joint_path[-1])  # where it ends (the tracking error's reference)
        self._next_joint_move()

    def _next_joint_move(self) -> None:
        q0, q1 = self.q.copy(), self._joint_path.pop(0)
        self._joint_move = (self.data.time, max(float(np.max(np.abs(q1 - q0))) / self._joint_speed, 0.02), q0, q1)

    def _end_joint_move(self) -> None:
        if self._joint_move is not None:
            self._joint_move, self._joint_path = None, []
            self._hold_pos, self._hold_rot = self.commanded_pose()

    def move_along(self, poses: typing.Sequence[tuple[np.ndarray, np.ndarray]], speed: float = SPEED) -> None:
        """Straight moves through the via-points ``poses`` (position, rotation) in turn, each starting as the
        last one's reference ends (for moves no skill follows, such as the way to the park posture after a drop)."""
        self.move_to(*poses[0], speed)
        self._queue = [(np.asarray(p, float), r, speed) for p, r in poses[1:]]

    def _start(self, pos: np.ndarray, rot: np.ndarray, speed: float) -> float:
        t = self.data.time
        p0, r0 = self._move.at(t) if self._move else (self._hold_pos, self._hold_rot)
        q0, q1 = _quat(r0), _quat(rot)
        turn = np.empty(3)
        mujoco.mju_subQuat(turn, q1, q0)
        duration = max(np.linalg.norm(pos - p0) / speed, np.linalg.norm(turn) / TURN_RATE, 0.2)
        self._move = Move(t, duration, p0.copy(), np.asarray(pos, float).copy(), q0, q1, turn)
        return duration

    def stop(self) -> None:
        """Hold the commanded pose: the arm stays where it is."""
        self._hold_pos, self._hold_rot = self.commanded_pose()
        self._move, self._queue, self._joint_move, self._joint_path = None, [], None, []

    def target_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Where the current move ends (or the pose held): grip-site position and rotation."""
        if self._move is not None:
            return self._move.end_pos.copy(), self._move.at(self._move.start_time + self._move.duration)[1]
        return self._hold_pos.copy(), self._hold_rot.copy()

    def move_done(self) -> bool:
        """Whether the last move's reference reached its end."""
        if self._joint_move is not None:
            return False
        return not self._queue and (self._move is None or self._move.done(self.data.time))

    def tracking_error(self) -> float:
        """Distance (m) between the measured grip site and the end of the current move (or the held pose)."""
        return float(np.linalg.norm(self.tracking_error_xyz()))

    def tracking_error_xyz(self) -> np.ndarray:
        """The end of the current move (or the held pose) minus the measured grip site (m)."""
        target = self._move.end_pos if self._move else self._hold_pos
        return target - self.data.site_xpos[self.arm.site]

    def set_opening(self, width: float, speed: float | None = None) -> None:
        """Command the distance between the finger pads (m); 0 squeezes whatever lies between them.

        With ``speed`` (m/s of opening) the command ramps there over the next control ticks instead of
        jumping: the pads meet the object slowly and the squeeze builds up, rather than striking it (a
        pad that strikes a thin object sinks into its edge and rides up over it)."""
        self._opening = float(np.clip(width, 0.0, MAX_OPENING))
        self._opening_speed, self._ramped_at = speed, self.data.time
        if speed is None:
            self.data.ctrl[self.arm.fingers] = self._opening / 2

    def opening_command(self) -> float:
        """The distance between the pads commanded now (m; while ramping, not yet the one asked for)."""
        return float(self.data.ctrl[self.arm.fingers[0]] * 2)

    def opening_settled(self) -> bool:
        """Whether the opening command reached what :meth:`set_opening` asked for."""
        return abs(self.opening_command() - self._opening) < 1e-6

    def _payload_offset(self) -> np.ndarray:
        """Joint offsets (rad) that make the position servos hold the payload's weight where the IK put the
        hand (feedforward: each servo's torque is its stiffness times its offset), instead of sagging
        centimetres under a heavy object at full reach. ``scratch`` holds the commanded posture's kinematics
        after the IK step."""
        if self.payload <= 0.0:
            return 0.0
        ik.forward(self.model, self.scratch, self.arm, self.q)
        jac = np.zeros((3, self.model.nv))
        mujoco.mj_jacSite(self.model, self.scratch, jac, None, self.arm.site)
        torque = jac[2, self.arm.dofs] * self.payload * -self.model.opt.gravity[2]
        return torque / self._stiffness

    def update(self) -> None:
        """One control tick: an IK step towards the reference pose, then command the joint servos.

        An arm holding a pose it has converged to costs nothing.
        """
        if self._opening_speed is not None:
            now = self.opening_command()
            step = self._opening_speed * (self.data.time - self._ramped_at)
            self._ramped_at = self.data.time
            self.data.ctrl[self.arm.fingers] = (now + float(np.clip(self._opening - now, -step, step))) / 2
        if self._joint_move is not None:
            start, duration, q0, q1 = self._joint_move
            f = float(np.clip((self.data.time - start) / duration, 0.0, 1.0))
            self.q = q0 + f * f * (3 - 2 * f) * (q1 - q0)
            self.data.ctrl[self.arm.actuators] = self.q + self._payload_offset()
            if f >= 1.0:
                if self._joint_path:
                    self._next_joint_move()
                else:
                    self._end_joint_move()
                    self.residual = 0.0
            return
        if self._move is None and self.residual < 1e-4:
            return
        pos, rot = self._move.at(self.data.time) if self._move else (self._hold_pos, self._hold_rot)
        self.q, err = ik.step_towards(self.model, self.scratch, self.arm, self.q, pos, rot)
        self.residual = float(np.linalg.norm(err))
        self.data.ctrl[self.arm.actuators] = self.q + self._payload_offset()
        if self._move is not None and self._move.done(self.data.time):
            self._hold_pos, self._hold_rot = self._move.end_pos, rot
            self._move = None
            if self._queue:
                self._start(*self._queue.pop(0))
