"""Skills on the real simulation: friction grasps, blocked lifts, drops judged by simulated positions, failures."""

import mujoco
import numpy as np
import pytest

from robot_sim import skills
from robot_sim.skills import Status
from tasks.cleanup.drop import Drop


def test_lifting_the_rusk_under_the_milk_is_blocked_and_moves_nothing(robot):
    before = {n: robot.world.position(n) for n in ("rusk", "soy_milk")}
    lift = skills.Lift(robot, "rusk")
    assert skills.run(robot, lift) is Status.FAILURE
    assert lift.reason == "blocked: soy_milk on top"
    for name, pos in before.items():
        assert np.linalg.norm(robot.world.position(name) - pos) < 1e-3
    assert robot.held == {}


def test_lift_holds_by_friction_and_drop_puts_the_milk_in_the_box(robot):
    assert robot.model.neq == 0  # no weld: only the fingers hold
    start = robot.world.position("soy_milk")
    lift = skills.Lift(robot, "soy_milk")
    assert skills.run(robot, lift) is Status.SUCCESS
    assert robot.holding(lift.hand, "soy_milk") and not robot.supported("soy_milk")
    assert robot.world.position("soy_milk")[2] > start[2] + 0.02  # off the rusk (the carry lifts it further)
    assert robot.held[lift.hand].object == "soy_milk"

    drop = Drop(robot, "soy_milk")
    assert skills.run(robot, drop) is Status.SUCCESS
    for _ in range(round(0.5 / robot.tick_period)):  # let it come to rest
        robot.tick()
    assert robot.world.in_box("soy_milk")
    assert robot.world.objects_in_box() == ["soy_milk"]
    assert not any(robot.pads_touching(lift.hand, "soy_milk"))
    assert robot.dropped == ["soy_milk"] and robot.held == {}


def test_lift_then_drop_of_a_simulated_second_object_uses_another_spot(robot):
    for name in ("soy_milk", "cereal_bars"):
        assert skills.run(robot, skills.Lift(robot, name)) is Status.SUCCESS
        assert skills.run(robot, Drop(robot, name)) is Status.SUCCESS
    for _ in range(round(0.5 / robot.tick_period)):  # let it come to rest
        robot.tick()
    assert set(robot.world.objects_in_box()) == {"soy_milk", "cereal_bars"}
    gap = np.abs(robot.world.position("soy_milk") - robot.world.position("cereal_bars"))
    assert max(gap[0], gap[1]) > 0.07 and gap[2] < 0.03  # side by side on the bottom, not piled


def test_locating_an_object_that_is_not_there_fails_not_visible_after_looking_for_a_moment(robot):
    for skill in (skills.Locate(robot, "teapot"), skills.Lift(robot, "teapot"), skills.Locate(robot, "cereal_bars")):
        start = robot.time
        assert skills.run(robot, skill) is Status.FAILURE
        assert skill.reason == "not visible"
        assert robot.time - start == pytest.approx(skills.LOOK_TIME, abs=robot.tick_period / 2)


def test_an_object_that_comes_into_view_while_the_robot_looks_is_found(robot):
    locate = skills.Locate(robot, "cereal_bars")
    start = robot.time
    for _ in range(5):
        assert locate.step() is Status.RUNNING and locate.observation is None
        robot.tick()
    milk = robot.model.jnt_qposadr[robot.model.joint("soy_milk").id]
    box = robot.world.scene.box
    robot.data.qpos[milk : milk + 3] = [*box.centre, robot.world.scene.table.height + 0.06]  # someone cleared it
    robot.data.qvel[:] = 0
    mujoco.mj_forward(robot.model, robot.data)
    assert skills.run(robot, locate) is Status.SUCCESS
    assert robot.time - start < skills.LOOK_TIME
    assert np.linalg.norm(locate.observation.position - robot.world.position("cereal_bars")) < 1e-6


def test_locate_reports_the_pose_of_a_visible_object(robot):
    locate = skills.Locate(robot, "rusk")
    assert skills.run(robot, locate) is Status.SUCCESS
    assert np.allclose(locate.observation.position, robot.world.position("rusk"))
    assert np.allclose(locate.observation.size, robot.world.scene.object("rusk").size)


def test_an_object_out_of_reach_is_unreachable(make_robot):
    robot = make_robot({"name": "far", "size": [0.05, 0.08, 0.05], "mass": 0.1, "pose": [0.9, 0.35]})
    assert robot.look("far").visible
    lift = skills.Lift(robot, "far")
    assert skills.run(robot, lift) is Status.FAILURE and lift.reason == "unreachable"


def test_what_is_too_heavy_fails_at_once_before_the_arm_moves(make_robot):
    robot = make_robot({"name": "anvil", "size": [0.08, 0.12, 0.06], "mass": 30.0, "pose": [0.65, -0.15]})
    lift = skills.Lift(robot, "anvil")
    start, q = robot.time, robot.data.qpos[robot.world.arms["right"].qpos].copy()
    assert skills.run(robot, lift) is Status.FAILURE and lift.reason == "too heavy"
    assert robot.time - start <= robot.tick_period + 1e-9
    assert abs(robot.data.qpos[robot.world.arms["right"].qpos] - q).max() < 1e-3
    assert robot.held == {}


def test_timeout_and_cancel(robot):
    slow = skills.Lift(robot, "soy_milk")
    slow.timeout = 0.5
    assert skills.run(robot, slow) is Status.FAILURE and slow.reason == "timeout"

    lift = skills.Lift(robot, "cereal_bars")
    assert skills.run(robot, lift) is Status.FAILURE and lift.reason == "not visible"
    lift = skills.Lift(robot, "soy_milk")
    start = robot.time
    while robot.time < start + 0.2:  # a fifth of a second into the approach
        lift.step()
        robot.tick()
    lift.cancel()
    assert lift.status is Status.FAILURE and lift.reason == "cancelled"
    arm = robot.arms[lift.hand]
    held = arm.commanded_pose()[0]
    assert np.linalg.norm(held - lift.pregrasp) > 0.05  # still on its way
    for _ in range(25):
        robot.tick()
    assert np.linalg.norm(arm.commanded_pose()[0] - held) < 1e-3  # it stopped where it was


def test_drop_needs_a_held_object(robot):
    drop = Drop(robot, "rusk")
    assert skills.run(robot, drop) is Status.FAILURE and drop.reason == "not held"


def test_skills_never_advance_the_simulation(robot):
    lift = skills.Lift(robot, "soy_milk")
    t = robot.time
    for _ in range(5):
        lift.step()
    assert robot.time == t
    robot.tick()
    assert robot.time == pytest.approx(t + robot.tick_period)
