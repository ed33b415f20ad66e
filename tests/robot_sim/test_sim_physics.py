"""The physics of the robot model as compiled: actuator ranges, keyframes, contacts."""

import mujoco
import numpy as np

from robot_sim.arm import PARK, READY, key_id


def test_every_actuator_has_a_ctrlrange_within_its_joints_range(robot):
    m = robot.model
    assert m.nu == 18
    for a in range(m.nu):
        name = m.actuator(a).name
        assert m.actuator_ctrllimited[a], f"{name} has no ctrlrange"
        low, high = m.actuator_ctrlrange[a]
        joint = m.actuator_trnid[a, 0]
        assert low < high, name
        assert m.jnt_range[joint, 0] - 1e-9 <= low and high <= m.jnt_range[joint, 1] + 1e-9, name


def test_a_servo_target_beyond_the_joint_limit_is_clamped_to_the_limit(robot):
    arm = robot.world.arms["right"]
    robot.data.ctrl[arm.actuators[0]] = 10.0  # far beyond r_j1's range (-1, 2)
    for _ in range(100):
        robot.tick()
    assert robot.data.qpos[arm.qpos[0]] <= arm.upper[0] + 0.02


def test_the_arms_start_in_the_park_keyframe_and_the_ik_rests_in_the_ready_keyframe(robot):
    m = robot.model
    park, ready = m.key_qpos[key_id(m, PARK)], m.key_qpos[key_id(m, READY)]
    for side, arm in robot.world.arms.items():
        np.testing.assert_allclose(arm.park, park[arm.qpos])
        np.testing.assert_allclose(arm.rest, ready[arm.qpos])
        # simulated, after the world settled: the arm holds its park posture, the fingers half open
        np.testing.assert_allclose(robot.data.qpos[arm.qpos], arm.park, atol=0.01)
        np.testing.assert_allclose(robot.data.qpos[arm.finger_qpos], park[arm.finger_qpos], atol=0.002)
        # mirror images: j1, j4, j6 equal, the others opposite
        other = robot.world.arms["left" if side == "right" else "right"]
        np.testing.assert_allclose(arm.rest * [1, -1, -1, 1, -1, 1, -1], other.rest)


def test_the_ready_keyframe_points_the_grippers_down_where_the_model_says(robot):
    m = robot.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, key_id(m, READY))
    mujoco.mj_forward(m, d)
    for side, y in (("right", -0.32), ("left", 0.32)):
        site = robot.world.arms[side].site
        np.testing.assert_allclose(d.site_xpos[site], [0.45, y, 0.92], atol=0.02)
        assert d.site_xmat[site].reshape(3, 3)[:, 0] @ [0, 0, -1] > 0.99  # the grip axis points down
