"""``place`` at a pose the caller gives, task-neutral: the object ends there; a place out of reach is not tried."""

import numpy as np

from robot_sim import skills
from robot_sim.place import Place, PlaceTarget
from robot_sim.robot import Robot
from robot_sim.scene import scene_from_dict
from robot_sim.skills import Status
from tasks.cleanup.arena import cleanup_world


def _lift(robot):
    lift = skills.Lift(robot, "soy_milk")
    assert skills.run(robot, lift) is Status.SUCCESS, lift.reason
    return robot.held[lift.hand]


def test_place_puts_the_held_object_down_at_the_given_pose_and_frees_the_hand(robot):
    grip = _lift(robot)
    table = robot.world.scene.table.height
    spot = np.array([0.45, 0.25])  # free table, left of the rusk
    release = np.array([*spot, table + grip.depth + 0.005])
    place = Place(robot, "soy_milk", targets=[PlaceTarget(release, 0.0)])
    assert skills.run(robot, place) is Status.SUCCESS, place.reason
    for _ in range(round(0.5 / robot.tick_period)):  # let it come to rest
        robot.tick()
    pos = robot.world.position("soy_milk")
    assert np.linalg.norm(pos[:2] - spot) < 0.02
    assert abs(pos[2] - (table + grip.height / 2)) < 0.01  # standing on the table
    assert robot.held == {} and robot.world.objects_in_box() == []


def test_a_place_out_of_reach_is_skipped_for_the_next_one(robot):
    _lift(robot)
    table = robot.world.scene.table.height
    far = PlaceTarget(np.array([2.0, 0.0, table + 0.1]), 0.0)  # beyond the arm
    near = PlaceTarget(np.array([0.45, 0.25, table + 0.1]), 0.0)
    place = Place(robot, "soy_milk", targets=[far, near])
    assert skills.run(robot, place) is Status.SUCCESS, place.reason
    assert place.target is near and len(place.tried) == 1


def test_the_hand_turns_for_home_only_above_what_stands_beside_the_place():
    # An object put down 3 cm beside a 25 cm tall carton, the palm (27 cm long) along the carton's side: the
    # hand rises clear of the carton's top before it turns for its park posture. Turning on the way up, it
    # knocked the carton over (and in random scene 465841815 pushed the ketchup 3 cm along the box).
    doc = {"objects": [{"name": "tall", "size": [0.26, 0.06, 0.25], "mass": 0.8, "pose": [0.45, 0.25, 0]},
                       {"name": "item", "size": [0.06, 0.06, 0.06], "mass": 0.1, "pose": [0.55, 0.0, 0]}]}
    robot = Robot(cleanup_world(scene_from_dict(doc, "beside a tall carton")))
    lift = skills.Lift(robot, "item")
    assert skills.run(robot, lift) is Status.SUCCESS, lift.reason
    grip = robot.held[lift.hand]
    release = np.array([0.45, 0.165, robot.world.scene.table.height + grip.depth + 0.005])
    before = robot.world.position("tall").copy()
    place = Place(robot, "item", targets=[PlaceTarget(release, np.pi / 2)])
    while place.step() is Status.RUNNING or robot.going_home(place.hand):
        robot.tick()
    assert place.status is Status.SUCCESS, place.reason
    assert np.linalg.norm(robot.world.position("tall") - before) < 0.005
