"""Head-camera perception on the real simulation: the soy milk hides the cereal bars until it is cleared."""

import numpy as np

from robot_sim import skills
from robot_sim.perception import MIN_VISIBLE_FRACTION
from tasks.cleanup.drop import Drop


def test_cereal_bars_are_hidden_by_the_milk_and_seen_once_it_is_in_the_box(robot):
    bars = robot.look("cereal_bars")
    assert not bars.visible and bars.visible_fraction < MIN_VISIBLE_FRACTION / 2
    assert bars.position is None  # no pose of what the camera cannot see
    assert robot.look("soy_milk").visible and robot.look("rusk").visible

    assert skills.run(robot, skills.Lift(robot, "soy_milk")) is skills.Status.SUCCESS
    assert skills.run(robot, Drop(robot, "soy_milk")) is skills.Status.SUCCESS
    assert robot.world.in_box("soy_milk")

    bars = robot.look("cereal_bars")
    assert bars.visible and bars.visible_fraction > 2 * MIN_VISIBLE_FRACTION
    assert np.linalg.norm(bars.position - robot.world.position("cereal_bars")) < 1e-6


def test_the_robots_own_arm_hides_nothing(robot):
    lift = skills.Lift(robot, "soy_milk")
    while lift.step() is skills.Status.RUNNING and lift.phase != "close":
        robot.tick()
    grip = robot.data.site_xpos[robot.world.arms[lift.hand].site]
    milk = robot.world.position("soy_milk")
    assert np.linalg.norm(grip[:2] - milk[:2]) < 0.01  # the hand is right above the milk
    assert robot.look("soy_milk").visible_fraction > 0.95


def test_objects_out_of_frame_or_absent_are_not_visible(make_robot):
    robot = make_robot({"name": "far_left", "size": [0.05, 0.05, 0.05], "mass": 0.1, "pose": [0.25, 0.6]})
    assert robot.camera.visible_fraction(robot.data, "far_left") == 0.0
    assert not robot.look("teapot").visible
