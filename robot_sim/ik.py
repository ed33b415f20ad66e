"""Differential inverse kinematics: damped least squares on ``mj_jacSite``.

Kinematics run on a scratch ``MjData`` so that planning never disturbs the simulation.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from robot_sim.arm import ArmIndex

#: Damping of the least-squares solve: keeps steps bounded near singularities.
DAMPING = 0.05
#: Largest joint change of one iteration (rad).
MAX_STEP = 0.15
#: Pull towards the rest posture in the null space of the task (per iteration).
POSTURE_GAIN = 0.05
#: :func:`solve` gives up when the error has not shrunk by 1 % over this many iterations.
STALL_ITERATIONS = 20
#: Damping of the null-space projection: small enough that the pull's leak into the task is negligible.
NULL_SPACE_DAMPING = 1e-3
#: Within this distance (m) of the target the pull stops, so that it neither biases nor stalls the solution.
POSTURE_RADIUS = 0.01
_DAMPING_SQ, _NULL_SPACE_DAMPING_SQ = DAMPING**2 * np.eye(6), NULL_SPACE_DAMPING**2 * np.eye(6)


@dataclass(frozen=True)
class IKResult:
    """The outcome of :func:`solve`: joint angles and how far the site stays from the target."""

    q: np.ndarray
    position_error: float
    rotation_error: float

    def converged(self, position_tol: float = 0.005, rotation_tol: float = 0.05) -> bool:
        return self.position_error <= position_tol and self.rotation_error <= rotation_tol


def forward(model: mujoco.MjModel, scratch: mujoco.MjData, arm: ArmIndex, q: np.ndarray) -> None:
    """Put the arm at ``q`` in ``scratch`` and compute positions and the quantities Jacobians need."""
    scratch.qpos[arm.qpos] = q
    mujoco.mj_kinematics(model, scratch)
    mujoco.mj_comPos(model, scratch)


def pose_error(data: mujoco.MjData, site: int, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """The 6-vector (position, rotation vector in the world frame) that moves the site onto the target."""
    err = np.empty(6)
    err[:3] = pos - data.site_xpos[site]
    r = rot @ data.site_xmat[site].reshape(3, 3).T
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, r.ravel())
    mujoco.mju_quat2Vel(err[3:], quat, 1.0)
    return err


def dls_step(
    model: mujoco.MjModel, data: mujoco.MjData, arm: ArmIndex, err: np.ndarray, q: np.ndarray, posture_gain: float = POSTURE_GAIN
) -> np.ndarray:
    """One damped-least-squares joint step towards ``err``, with a null-space pull to the rest posture.

    Joint limits are handled by clamping: a joint the step would push past its limit is held there and the
    step solved again with the other joints (a plain clip would let the saturated joint absorb its share of
    the step for nothing, and the solve stalls short of targets the other joints reach). The pull is
    projected onto the null space of the task with almost no damping, so that it never
    leaks into the task: a damped projection lets it pull the hand centimetres off a target near the edge
    of the workspace, where the Jacobian is nearly singular.
    """
    jac = np.zeros((6, model.nv))
    mujoco.mj_jacSite(model, data, jac[:3], jac[3:], arm.site)
    full = jac[:, arm.dofs]
    free = np.ones(len(q), bool)
    pull = posture_gain * (arm.rest - q)
    for _ in range(len(q)):
        j = full * free
        jjt = j @ j.T
        exact = jjt + _NULL_SPACE_DAMPING_SQ
        jjt += _DAMPING_SQ
        dq = np.linalg.solve(jjt, err) @ j  # J^T (J J^T + l^2 I)^-1 err, as jjt is symmetric
        if posture_gain:
            p = pull * free
            dq += p - np.linalg.solve(exact, j @ p) @ j
        scale = np.max(np.abs(dq)) / MAX_STEP
        if scale > 1:
            dq = dq / scale
        saturated = free & (((q + dq < arm.lower) & (dq < 0)) | ((q + dq > arm.upper) & (dq > 0)))
        if not saturated.any():
            break
        free &= ~saturated
    return dq


def step_towards(
    model: mujoco.MjModel, scratch: mujoco.MjData, arm: ArmIndex, q: np.ndarray, pos: np.ndarray, rot: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """One IK step from ``q``; returns the new angles (within joint limits) and the error before the step.

    The rest-posture pull stops within :data:`POSTURE_RADIUS` of the target, as in :func:`solve`."""
    forward(model, scratch, arm, q)
    err = pose_error(scratch, arm.site, pos, rot)
    gain = POSTURE_GAIN if np.linalg.norm(err[:3]) > POSTURE_RADIUS else 0.0  # near the target the pull would fight it
    return np.clip(q + dls_step(model, scratch, arm, err, q, gain), arm.lower, arm.upper), err


def solve(
    model: mujoco.MjModel, scratch: mujoco.MjData, arm: ArmIndex, q0: np.ndarray, pos: np.ndarray, rot: np.ndarray, iterations: int = 150
) -> IKResult:
    """Joint angles that put the arm's grip site at ``pos`` with orientation ``rot``, starting from ``q0``.

    Stops early once within 0.5 mm and 0.005 rad, or once the error has shrunk by less than 1 % over
    :data:`STALL_ITERATIONS` iterations (a target out of reach, or a local minimum: more iterations would not
    get there). The pull to the rest posture stops within 1 cm of the target, so that it does not bias the
    solution.
    """
    q = q0.copy()
    history: list[float] = []
    for _ in range(iterations):
        forward(model, scratch, arm, q)
        err = pose_error(scratch, arm.site, pos, rot)
        if np.linalg.norm(err[:3]) < 5e-4 and np.linalg.norm(err[3:]) < 5e-3:
            break
        history.append(float(np.linalg.norm(err)))
        if len(history) > STALL_ITERATIONS and history[-1] > 0.99 * history[-1 - STALL_ITERATIONS]:
            break
        gain = POSTURE_GAIN if np.linalg.norm(err[:3]) > POSTURE_RADIUS else 0.0
        q = np.clip(q + dls_step(model, scratch, arm, err, q, gain), arm.lower, arm.upper)
    forward(model, scratch, arm, q)
    err = pose_error(scratch, arm.site, pos, rot)
    return IKResult(q=q, position_error=float(np.linalg.norm(err[:3])), rotation_error=float(np.linalg.norm(err[3:])))
