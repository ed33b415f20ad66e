"""Moves to checked postures (ArmController.move_through_postures), as simulated: the arm takes the postures a
planner checked, not whatever the differential IK finds on its own."""

import numpy as np

from robot_sim.robot import Robot
from robot_sim.scene import scene_from_dict
from robot_sim.world import World


def _robot() -> Robot:
    doc = {"box": {"centre": [0.42, 0.0], "inner_size": [0.2, 0.24], "height": 0.1},
           "objects": [{"name": "tea", "size": [0.07, 0.1, 0.06], "mass": 0.2, "pose": [0.6, -0.5, 0]}]}
    return Robot(World(scene_from_dict(doc, "a table")))


def test_the_arm_passes_through_the_postures_and_ends_at_the_last():
    robot = _robot()
    arm = robot.arms["left"]
    park = arm.arm.park.copy()
    up = park + np.array([-0.6, 0.3, 0.0, 0.4, 0.0, -0.3, 0.0])
    side = park + np.array([-0.3, 0.6, 0.2, 0.2, 0.0, 0.0, 0.0])
    arm.move_through_postures([up, side])
    seen, passed_up = [], False
    while not arm.move_done():
        robot.tick()
        seen.append(robot.data.qpos[arm.arm.qpos].copy())
        passed_up = passed_up or np.linalg.norm(arm.q - up) < 1e-6
        assert robot.time < 10
    for _ in range(50):
        robot.tick()
    assert passed_up  # the commanded posture went through the first one exactly
    assert np.linalg.norm(robot.data.qpos[arm.arm.qpos] - side) < 0.02  # the joints, as simulated, ended at the last
    assert np.allclose(arm.commanded_pose()[0], arm.pose_of(side)[0])
    # a Cartesian move afterwards starts from where it stands
    pos, rot = arm.commanded_pose()
    arm.move_to(pos + [0.0, 0.0, -0.05], rot)
    for _ in range(60):
        robot.tick()
    assert abs(robot.data.site_xpos[arm.arm.site][2] - (pos[2] - 0.05)) < 0.01
