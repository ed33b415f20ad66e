"""Drops beside what lies in the box, as simulated: the finger pads, which hang below the palm beside the
held object, do not come down on an object dropped before (found on random scene 548567872: the pad landed
on the coffee, the carry stalled, and the oats slipped out of the hand at the next place); an object that
fits beside the others only turned a quarter goes in turned, and a cylinder beside a tall one with the palm
turned the other way; small objects leave room for a long one still to come; an object put on an upright
cylinder lies within its circle."""

import mujoco
import numpy as np

from robot_sim import grasp, skills
from robot_sim.robot import Robot
from robot_sim.scene import scene_from_dict
from robot_sim.skills import Status
from tasks.cleanup import random_scene
from tasks.cleanup.arena import cleanup_world
from tasks.cleanup.drop import Drop, drop_targets
from tasks.cleanup.mission import run_mission

SCENE = {
    "box": {"centre": [0.361, -0.383], "inner_size": [0.2259, 0.3614], "height": 0.149},
    "objects": [
        {"name": "coffee", "size": [0.0437, 0.0847, 0.1031], "mass": 0.323, "pose": [0.6191, -0.4453, -0.2]},
        {"name": "oats", "size": [0.1147, 0.0514, 0.1014], "mass": 0.332, "pose": [0.2759, -0.0229, 101.5]},
    ],
}


def _hand_touches(robot: Robot, side: str, name: str) -> bool:
    m, d = robot.model, robot.data
    hand, geom = set(robot.world.arms[side].bodies), mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
    return any(geom in (c.geom1, c.geom2) and ({int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])} & hand)
               for c in d.contact[:d.ncon])


def _lift(robot: Robot, name: str, side: str) -> None:
    lift = skills.Lift(robot, name, hand=side)
    assert skills.run(robot, lift) is Status.SUCCESS, lift.reason


def test_the_pads_keep_clear_of_what_lies_beside_the_place_and_the_drop_succeeds():
    robot = Robot(cleanup_world(scene_from_dict(SCENE, "beside")))
    _lift(robot, "coffee", "right")
    assert skills.run(robot, Drop(robot, "coffee")) is Status.SUCCESS
    _lift(robot, "oats", "left")
    grip = robot.held["left"]
    rot = robot.arms["left"].commanded_pose()[1]
    targets = drop_targets(robot, grip, float(np.arctan2(-rot[0, 1], rot[1, 1])), hand="left")
    assert targets
    (pc, ph, top), = robot.placed  # the coffee's footprint (with the gap round it) and its top
    for t in targets:  # no place puts a pad's tip over the coffee lower than its top
        for (x, y), _, _ in grasp.pad_rectangles(t.release, t.yaw, grip.width):
            over = np.all(np.abs(np.array([x, y]) - pc) < ph + grasp.PAD_WIDTH / 2)
            assert not over or t.release[2] - grasp.PAD_TIP_BELOW_SITE > top
    drop = Drop(robot, "oats")
    touched = False
    while drop.step() is Status.RUNNING:
        robot.tick()
        touched = touched or _hand_touches(robot, "left", "coffee")
    assert drop.status is Status.SUCCESS, drop.reason
    assert not touched
    assert robot.world.in_box("coffee") and robot.world.in_box("oats")


def test_an_object_that_fits_only_turned_a_quarter_goes_in_turned():
    # random scene 1596931446 (3 objects): after two cylinders, the 20 x 13 cm milk carton had no place on
    # the bottom of the 37 x 23 cm box the way the least turn of the wrist holds it, and no pile to lie on:
    # 'unreachable by either arm'. Turned a quarter more, it fits beside them.
    rs = random_scene(1596931446, objects=3)
    result = run_mission(rs.scene, rs.demonstrations)
    assert result.success, result.message
    assert set(result.objects_in_box) == set(rs.scene.names)


def test_a_cylinder_goes_in_beside_a_tall_one_with_the_palm_turned_the_other_way():
    # random scene 1862113995 (2 objects): a 24.5 cm mug stands in the 22 x 35 cm box, 12 cm above its rim.
    # The 14 cm jar fits on the bottom beside it, but the palm, 27 cm long across the grip, lay over the mug
    # the way the wrist held the jar: released above the mug, the jar would fall 12 cm, so no place was
    # left ('unreachable by either arm'). A cylinder may be held either way: the palm turned a quarter
    # keeps off the mug.
    rs = random_scene(1862113995, objects=2)
    robot = Robot(cleanup_world(rs.scene))
    result = run_mission(rs.scene, rs.demonstrations, robot=robot)
    assert result.success, result.message
    bottom = rs.scene.table.height + rs.scene.box.wall
    for name in ("jar", "mug"):  # the jar on the box's bottom, the mug still upright beside it
        assert abs(robot.data.xpos[robot.world.body(name)][2] - rs.scene.object(name).size[2] / 2 - bottom) < 0.005


def test_small_objects_leave_room_for_a_long_one_still_on_the_table():
    # random scene 890435399 (4 objects): the jar, the flour and the noodles went into the 20 x 33 cm box
    # first, each nearest the corner the arm reaches best, and left no straight run long enough for the
    # 19 cm candle ('unreachable by either arm'). A place that leaves room for what is still on the table
    # comes first.
    rs = random_scene(890435399, objects=4)
    result = run_mission(rs.scene, rs.demonstrations)
    assert result.success, result.message
    assert [a.object for a in result.attempts if a.status == "success"][-1] == "candle"


def test_an_object_put_on_an_upright_cylinder_lies_within_its_circle_not_on_the_corners_round_it():
    # random scene 1462263037 (2 objects): the juice was put on the oats, a 13.7 cm cylinder standing in the
    # box, at a corner of the square round its top (60 % of the juice's footprint over that square, little of
    # it over the circle): it fell off, out of the box, and lay on the table ('missed the box').
    doc = {"box": {"centre": [0.569, -0.289], "inner_size": [0.2, 0.2842], "height": 0.141},
           "objects": [{"name": "oats", "size": [0.137, 0.137, 0.1948], "mass": 1.856, "pose": [0.6361, 0.0586, 10.2], "shape": "cylinder"},
                       {"name": "juice", "size": [0.046, 0.046, 0.0966], "mass": 0.138, "pose": [0.3596, 0.004, 56.1], "shape": "cylinder"}]}
    robot = Robot(cleanup_world(scene_from_dict(doc, "on a cylinder")))
    _lift(robot, "oats", "right")
    assert skills.run(robot, Drop(robot, "oats")) is Status.SUCCESS
    oats = robot.look("oats")
    _lift(robot, "juice", "right")
    grip, rot = robot.held["right"], robot.arms["right"].commanded_pose()[1]
    for t in drop_targets(robot, grip, float(np.arctan2(-rot[0, 1], rot[1, 1])), hand="right"):
        (cx, cy), half, _ = t.footprint
        nearest = np.clip(oats.position[:2], np.array([cx, cy]) - half, np.array([cx, cy]) + half)
        on_it = t.release[2] - grip.depth > oats.position[2]
        if on_it:  # on the oats: its centre well inside the circle
            assert np.linalg.norm(np.array([cx, cy]) - oats.position[:2]) < oats.size[0] / 2 - grip.size[0] / 4
        else:  # beside it: clear of the circle
            assert np.linalg.norm(nearest - oats.position[:2]) >= oats.size[0] / 2
    drop = Drop(robot, "juice")
    assert skills.run(robot, drop) is Status.SUCCESS, drop.reason
    assert robot.world.in_box("juice") and robot.world.in_box("oats")
