"""Damped least squares IK on mj_jacSite: reaches the workspace, respects joint limits, admits what it cannot reach."""

import mujoco
import numpy as np
import pytest

from robot_sim import ik
from robot_sim.control import top_down


TABLE_TARGETS = [(0.45, 0.0, 0.80), (0.56, 0.05, 0.78), (0.6, 0.2, 0.9)]
BOX_TARGETS = [(0.24, -0.42, 0.95), (0.48, -0.42, 0.95)]  # the box is on the right


@pytest.mark.parametrize(
    "side, target", [(s, t) for s in ("right", "left") for t in TABLE_TARGETS] + [("right", t) for t in BOX_TARGETS]
)
def test_ik_reaches_table_targets_pointing_down(robot, side, target):
    arm = robot.world.arms[side]
    scratch = mujoco.MjData(robot.model)
    rot = top_down(0.3)
    result = ik.solve(robot.model, scratch, arm, arm.rest, np.array(target), rot)
    assert result.converged(position_tol=1e-3, rotation_tol=0.01)
    assert np.all(result.q >= arm.lower) and np.all(result.q <= arm.upper)
    ik.forward(robot.model, scratch, arm, result.q)
    assert np.linalg.norm(scratch.site_xpos[arm.site] - target) < 1e-3


def test_ik_does_not_pretend_to_reach_the_far_end_of_the_table(robot):
    arm = robot.world.arms["right"]
    result = ik.solve(robot.model, mujoco.MjData(robot.model), arm, arm.rest, np.array([0.95, 0.5, 0.78]), top_down(0.0))
    assert not result.converged()
    assert result.position_error > 0.05
