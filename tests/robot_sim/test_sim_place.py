"""``place`` at a pose the caller gives, task-neutral: the object ends there; a place out of reach is not tried."""

import numpy as np

from robot_sim import skills
from robot_sim.place import Place, PlaceTarget
from robot_sim.skills import Status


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
