"""The grasp envelope, as simulated: boxes and cylinders of several heights and masses are lifted and
dropped into the box; what is outside the envelope fails at once, before any arm moves."""

import numpy as np
import pytest

from robot_sim import skills
from robot_sim.robot import Robot
from robot_sim.scene import scene_from_dict
from robot_sim.skills import Status
from tasks.cleanup.arena import cleanup_world
from tasks.cleanup.drop import Drop

BOX = {"centre": [0.36, -0.42], "inner_size": [0.36, 0.22], "height": 0.12}


def _robot(obj: dict, pose=(0.45, -0.05, 15)) -> Robot:
    return Robot(cleanup_world(scene_from_dict({"box": BOX, "objects": [dict(obj, name="item", pose=list(pose))]}, "envelope")))


@pytest.mark.parametrize(
    "obj",
    [
        {"size": [0.08, 0.10, 0.02], "mass": 0.2},
        {"size": [0.08, 0.10, 0.06], "mass": 0.3},
        {"size": [0.08, 0.10, 0.12], "mass": 0.4},
        {"size": [0.08, 0.09, 0.18], "mass": 0.5},
        {"size": [0.08, 0.09, 0.25], "mass": 0.6},
        {"size": [0.08, 0.10, 0.01], "mass": 0.1},
        {"shape": "cylinder", "size": [0.07, 0.07, 0.25], "mass": 0.5},
        {"shape": "cylinder", "size": [0.10, 0.10, 0.10], "mass": 0.4},
        {"size": [0.10, 0.12, 0.10], "mass": 3.0},
    ],
    ids=["2cm", "6cm", "12cm", "18cm", "25cm", "1cm-thin", "cylinder-25cm", "cylinder-10cm", "3kg"],
)
@pytest.mark.parametrize("pose", [(0.45, -0.05, 15), (0.62, -0.18, -70)], ids=["near", "far-turned"])
def test_objects_in_the_envelope_are_lifted_and_dropped_into_the_box(obj, pose):
    robot = _robot(obj, pose)
    start = robot.world.position("item")
    lift = skills.Lift(robot, "item")
    assert skills.run(robot, lift) is Status.SUCCESS, lift.reason
    assert robot.world.position("item")[2] > start[2] + 0.02 and not robot.supported("item")
    drop = Drop(robot, "item")
    assert skills.run(robot, drop) is Status.SUCCESS, drop.reason
    for _ in range(400):  # the arm goes home past what it dropped (a tall object near its park once met it)
        robot.tick()
        if not robot.going_home(drop.hand):
            break
    for _ in range(25):
        robot.tick()
    assert not robot.going_home(drop.hand)
    assert robot.world.objects_in_box() == ["item"] and robot.held == {}


def test_a_5_kg_box_fails_too_heavy_at_once_before_any_arm_moves():
    robot = _robot({"size": [0.10, 0.12, 0.10], "mass": 5.0})
    q = robot.data.qpos.copy()
    lift = skills.Lift(robot, "item")
    t0 = robot.time
    assert skills.run(robot, lift) is Status.FAILURE and lift.reason == "too heavy"
    assert robot.time - t0 <= robot.tick_period + 1e-9
    arms = np.concatenate([a.qpos for a in robot.world.arms.values()])
    assert np.abs(robot.data.qpos[arms] - q[arms]).max() < 1e-3


def test_too_wide_and_too_thin_are_named_at_once():
    for obj, reason in (({"size": [0.2, 0.2, 0.05], "mass": 0.3}, "too wide"), ({"size": [0.1, 0.1, 0.006], "mass": 0.05}, "too thin")):
        robot = _robot(obj)
        lift = skills.Lift(robot, "item")
        assert skills.run(robot, lift) is Status.FAILURE and lift.reason == reason
