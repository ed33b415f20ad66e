"""Objects that do not stand as the scene put them, as simulated: a box knocked onto its side and a cylinder
lying down are seen as they rest and dropped into the box, an object that leans is seen as the upright box
round it; and the open hand does not knock over a tall object on its way to it."""

import math

import mujoco
import numpy as np
import pytest

from robot_sim import skills
from robot_sim.perception import resting_frame
from robot_sim.reasons import is_wait
from robot_sim.robot import Robot
from robot_sim.scene import scene_from_dict
from robot_sim.skills import Status
from tasks.cleanup.arena import cleanup_world
from tasks.cleanup.drop import Drop

BOX = {"centre": [0.36, -0.42], "inner_size": [0.36, 0.22], "height": 0.12}


def _robot(obj: dict, pose=(0.45, -0.05, 15), quat=None, box=BOX) -> Robot:
    """A robot with one object ``item``; with ``quat`` (w, x, y, z) it is turned so before it settles on the table."""
    robot = Robot(cleanup_world(scene_from_dict({"box": box, "objects": [dict(obj, name="item", pose=list(pose))]}, "lying"), settle=0.0))
    world = robot.world
    adr = world.model.jnt_qposadr[world.model.body_jntadr[world.body("item")]]
    if quat is not None:
        world.data.qpos[adr + 3:adr + 7] = quat
        half = np.abs(_matrix(quat)) @ (np.array(obj["size"]) / 2)
        world.data.qpos[adr + 2] = world.scene.table.height + half[2] + 0.002
    mujoco.mj_forward(world.model, world.data)
    world.step(round(0.5 / world.model.opt.timestep))
    return robot


def _matrix(quat) -> np.ndarray:
    m = np.empty(9)
    mujoco.mju_quat2Mat(m, np.asarray(quat, float))
    return m.reshape(3, 3)


def _about(axis: str, degrees: float) -> np.ndarray:
    a = math.radians(degrees) / 2
    v = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}[axis]
    return np.array([math.cos(a), *(math.sin(a) * np.array(v))])


def _lift_and_drop(robot: Robot) -> None:
    lift = skills.Lift(robot, "item")
    assert skills.run(robot, lift) is Status.SUCCESS, lift.reason
    drop = Drop(robot, "item")
    assert skills.run(robot, drop) is Status.SUCCESS, drop.reason
    assert robot.world.in_box("item")


def test_a_box_on_its_side_is_seen_as_it_lies_and_dropped_into_the_box():
    size = [0.06, 0.09, 0.20]  # 20 cm tall, knocked over onto its 6 x 20 side: 9 cm across the top
    robot = _robot({"size": size, "mass": 0.4}, quat=_about("x", 90))
    obs = robot.look("item")
    true = robot.data.xmat[robot.world.body("item")].reshape(3, 3)
    assert abs(true[2, 2]) < 0.05  # it lies on its side in the physics
    np.testing.assert_allclose(sorted(obs.size[:2]), [0.06, 0.20], atol=1e-9)
    assert obs.size[2] == pytest.approx(0.09)  # the side it stands on is its height now
    assert obs.tilt < 0.05
    # the frame seen and the extents along it describe the box the physics holds: the same corners
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    seen = sorted(map(tuple, np.round(corners * obs.size / 2 @ obs.rotation.T, 6)))
    held = sorted(map(tuple, np.round(corners * np.array(size) / 2 @ true.T, 6)))
    np.testing.assert_allclose(seen, held, atol=1e-6)
    assert obs.yaw == pytest.approx(math.atan2(obs.rotation[1, 0], obs.rotation[0, 0]))
    _lift_and_drop(robot)


def test_a_cylinder_lying_down_is_seen_as_the_box_round_it_and_dropped_into_the_box():
    robot = _robot({"shape": "cylinder", "size": [0.06, 0.06, 0.18], "mass": 0.3}, quat=_about("y", 90))
    obs = robot.look("item")
    assert obs.shape == "box"
    np.testing.assert_allclose(obs.size, [0.18, 0.06, 0.06], atol=1e-9)
    axis = robot.data.xmat[robot.world.body("item")].reshape(3, 3)[:, 2]
    assert abs(abs(np.dot(obs.rotation[:, 0], axis)) - 1) < 1e-9  # its length along the cylinder's axis
    _lift_and_drop(robot)


def _surface(rot: np.ndarray, size, shape: str) -> np.ndarray:
    """Points on the object's surface (a box's corners, a cylinder's rims), about its centre."""
    half = np.array(size) / 2
    if shape == "box":
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    else:
        a = np.linspace(0, 2 * np.pi, 720, endpoint=False)
        local = np.concatenate([np.c_[half[0] * np.cos(a), half[0] * np.sin(a), np.full_like(a, z)] for z in (-half[2], half[2])])
    return local @ rot.T


@pytest.mark.parametrize("shape,size", [("box", [0.08, 0.10, 0.12]), ("cylinder", [0.07, 0.07, 0.12])])
def test_an_object_that_leans_is_seen_as_the_upright_box_round_it(shape, size):
    half = np.array(size) / 2
    for degrees in (0.0, 5.0, 30.0, 60.0, 85.0):
        rot = _matrix(_about("z", 40)) @ _matrix(_about("x", degrees))  # a lean, then a turn about the vertical
        frame, extents, seen_as, tilt = resting_frame(rot, half if shape == "box" else half[[0, 2]], shape)
        np.testing.assert_allclose(frame[:, 2], [0, 0, 1], atol=1e-12)  # upright, turned with the object
        assert np.linalg.det(frame) == pytest.approx(1.0)
        lean = min(degrees, 90 - degrees) if shape == "box" else (degrees if degrees <= 45 else 90 - degrees)
        assert math.degrees(tilt) == pytest.approx(lean, abs=1e-6)
        assert seen_as == ("cylinder" if shape == "cylinder" and degrees == 0 else "box")
        # the box seen holds the whole object and touches it on every side (a bounding box, not a guess)
        inside = _surface(rot, size, shape) @ frame
        np.testing.assert_allclose(inside.max(axis=0), extents / 2, atol=1e-4)
        np.testing.assert_allclose(inside.min(axis=0), -extents / 2, atol=1e-4)


def test_a_leaning_object_is_seen_with_its_highest_point_as_its_top():
    # caught as it leans 40 degrees on its way down: the grasp and every clearance take its top from here
    robot = _robot({"size": [0.06, 0.09, 0.14], "mass": 0.3})
    world = robot.world
    adr = world.model.jnt_qposadr[world.model.body_jntadr[world.body("item")]]
    world.data.qpos[adr + 3:adr + 7] = _about("x", 40)
    world.data.qpos[adr + 2] += 0.03
    mujoco.mj_forward(world.model, world.data)
    obs = robot.look("item")
    assert obs.tilt == pytest.approx(np.radians(40))
    geom = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_GEOM, "item")
    corners = world.data.geom_xpos[geom] + _surface(world.data.geom_xmat[geom].reshape(3, 3), [0.06, 0.09, 0.14], "box")
    assert obs.position[2] + obs.size[2] / 2 == pytest.approx(corners[:, 2].max())
    assert obs.position[2] - obs.size[2] / 2 == pytest.approx(corners[:, 2].min())


def test_the_open_hand_comes_over_a_tall_box_without_knocking_it_over():
    # 24 cm tall on the way of the right hand from its park posture: a straight climb to above it passes the
    # open fingers through its near top edge (found on random scene 702913701, where it fell over)
    robot = _robot({"size": [0.1656, 0.1128, 0.2438], "mass": 0.829}, pose=(0.4375, -0.2889, 152.8),
                   box={"centre": [0.535, 0.184], "inner_size": [0.388, 0.242], "height": 0.145})
    body = robot.world.body("item")
    lift = skills.Lift(robot, "item", hand="right")
    lowest = 1.0
    while lift.step() is Status.RUNNING and lift.phase in ("looking", "approach"):
        robot.tick()
        lowest = min(lowest, float(robot.data.xmat[body][8]))
    assert lowest > 0.999  # it stood upright until the fingers closed on it
    assert skills.run(robot, lift) is Status.SUCCESS, lift.reason


def test_a_move_whose_ik_sticks_in_a_local_minimum_goes_on_in_joint_space():
    # random scene 685236309: the left arm, where its last drop left it, reaches for the biscuits in front of
    # the torso; tracked from there, the differential IK stalls 8 cm short against two joint limits, while
    # from the ready posture it reaches the approach (as the reachability check found)
    doc = {"box": {"centre": [0.567, -0.252], "inner_size": [0.3353, 0.5365], "height": 0.105},
           "robot": {"left": [1.2505, -0.0965, -1.3039, -2.249, 0.4181, 2.1999, 1.5452]},
           "objects": [{"name": "item", "size": [0.0329, 0.0438, 0.0256], "mass": 0.05, "pose": [0.217, 0.0831, 129.7]}]}
    stuck = Robot(cleanup_world(scene_from_dict(doc, "local minimum")))
    obs, arm = stuck.look("item"), stuck.arms["left"]
    plan = skills.plan_lift(stuck, obs)
    arm.move_to(*skills.approach_path(stuck, *arm.commanded_pose(), plan, obs)[0])  # tracked plainly
    for _ in range(200):
        stuck.tick()
    assert arm.residual > skills.STUCK_RESIDUAL and arm.tracking_error() > 0.05
    robot = Robot(cleanup_world(scene_from_dict(doc, "local minimum")))
    lift = skills.Lift(robot, "item", hand="left")
    assert skills.run(robot, lift) is Status.SUCCESS, lift.reason
    assert robot.world.position("item")[2] > robot.world.scene.table.height + 0.05


def test_a_neighbour_that_holds_the_palm_off_the_object_is_a_wait_and_the_lift_works_once_it_is_gone():
    # random scene 993205941: beside the 3.7 cm jam stand the box wall one way and a stack (vinegar, zwieback
    # on it, 13 cm) the other; the palm, 27 cm long across the grip, clear of either, held the pads above the
    # jam's top: 'slipped' three times. It is a wait now, and once the zwieback is in the box, the lift works.
    doc = {"box": {"centre": [0.509, 0.386], "inner_size": [0.5081, 0.3176], "height": 0.133},
           "objects": [{"name": "jam", "size": [0.057, 0.0469, 0.037], "mass": 0.05, "pose": [0.5032, 0.114, -20.7]},
                       {"name": "vinegar", "size": [0.0992, 0.0596, 0.0447], "mass": 0.2, "pose": [0.6131, 0.0155, -172.6]},
                       {"name": "zwieback", "size": [0.049, 0.0441, 0.0875], "mass": 0.2, "on": "vinegar"}]}
    robot = Robot(cleanup_world(scene_from_dict(doc, "held off")))
    lift = skills.Lift(robot, "jam")
    assert lift.step() is Status.FAILURE and lift.reason == "blocked: zwieback beside"
    assert is_wait(lift.reason)
    away = skills.Lift(robot, "zwieback")
    assert skills.run(robot, away) is Status.SUCCESS, away.reason
    assert skills.run(robot, Drop(robot, "zwieback")) is Status.SUCCESS
    lift = skills.Lift(robot, "jam")
    assert skills.run(robot, lift) is Status.SUCCESS, lift.reason
