"""Stacks, a hidden object, ten objects and a move that cannot get there, as simulated (issue 8's acceptance):
positions from the physics, times in simulated seconds, reasons from the skills."""

import numpy as np

from robot_sim import skills
from robot_sim.control import top_down
from robot_sim.reach import reach
from robot_sim.robot import Robot
from robot_sim.scene import load_scene, scene_from_dict
from tasks.cleanup import SCENE, random_scene
from tasks.cleanup.arena import cleanup_world
from tasks.cleanup.mission import run_mission
from tests.tasks.mission_demos import lift_drop_demos

#: Two stacks of three: a crate, a tray and a cup; a book, a tin and a box of tea.
TWO_STACKS = {
    "box": {"centre": [0.56, -0.42], "inner_size": [0.50, 0.32], "height": 0.10},
    "objects": [
        {"name": "crate", "size": [0.14, 0.11, 0.05], "mass": 0.4, "pose": [0.36, -0.06, 10]},
        {"name": "tray", "size": [0.11, 0.09, 0.04], "mass": 0.2, "on": "crate", "offset": [0.0, 0.0, -15]},
        {"name": "cup", "size": [0.07, 0.07, 0.08], "mass": 0.15, "shape": "cylinder", "on": "tray"},
        {"name": "book", "size": [0.13, 0.16, 0.03], "mass": 0.5, "pose": [0.56, 0.10, -20]},
        {"name": "tin", "size": [0.09, 0.09, 0.05], "mass": 0.3, "shape": "cylinder", "on": "book"},
        {"name": "tea", "size": [0.06, 0.08, 0.10], "mass": 0.2, "on": "tin", "offset": [0.0, 0.0, 30]},
    ],
}
#: A jar on a crate hides a flat bar behind them from the head camera; a mug and a soap stand beside.
HIDDEN = {
    "box": {"centre": [0.40, -0.42], "inner_size": [0.42, 0.26], "height": 0.10},
    "objects": [
        {"name": "crate", "size": [0.10, 0.16, 0.06], "mass": 0.3, "pose": [0.45, 0.05, 0]},
        {"name": "jar", "size": [0.07, 0.07, 0.10], "mass": 0.3, "shape": "cylinder", "on": "crate"},
        {"name": "bar", "size": [0.06, 0.12, 0.03], "mass": 0.1, "pose": [0.555, 0.06, 0]},
        {"name": "mug", "size": [0.08, 0.08, 0.09], "mass": 0.25, "shape": "cylinder", "pose": [0.40, 0.30, 0]},
        {"name": "soap", "size": [0.09, 0.06, 0.04], "mass": 0.12, "pose": [0.62, -0.15, 35]},
    ],
}


class Bystanders:
    """Called after every control tick: how far each object has moved from where it started before a finger
    pad first touched it (a bystander that the robot bumps or drags moves before its own turn)."""

    def __init__(self, robot: Robot):
        world = robot.world
        self.world, self.names = world, world.scene.names
        self.start = {n: world.position(n) for n in self.names}
        self.pads = {g for side in world.arms.values() for g in side.pads}
        self.touched: dict[str, float] = {}
        self.moved = {n: 0.0 for n in self.names}

    def __call__(self, robot: Robot) -> None:
        m, d = robot.model, robot.data
        for c in d.contact[: d.ncon]:
            for pad, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                name = m.body(m.geom_bodyid[other]).name
                if pad in self.pads and name in self.start:
                    self.touched.setdefault(name, robot.time)
        for n in self.names:
            if n not in self.touched:
                self.moved[n] = max(self.moved[n], float(np.linalg.norm(self.world.position(n) - self.start[n])))


def _run(robot: Robot, *orders: list[str]):
    watch = Bystanders(robot)
    return watch, run_mission(robot.world.scene, lift_drop_demos(*orders), robot=robot, on_tick=watch)


def test_six_objects_in_two_stacks_go_into_the_box_and_no_bystander_moves_a_centimetre():
    robot = Robot(cleanup_world(scene_from_dict(TWO_STACKS, "two stacks")))
    watch, result = _run(robot, ["cup", "tray", "crate", "tea", "tin", "book"], ["tea", "cup", "tin", "tray", "book", "crate"])
    assert result.success, result.message
    assert sorted(result.objects_in_box) == sorted(robot.world.scene.names)
    assert set(watch.touched) == set(robot.world.scene.names)  # each was gripped, none pushed in
    assert max(watch.moved.values()) < 0.01, watch.moved


def test_an_object_hidden_behind_a_stack_of_two_is_found_once_the_stack_is_cleared():
    robot = Robot(cleanup_world(scene_from_dict(HIDDEN, "hidden")))
    assert not robot.look("bar").visible
    watch, result = _run(robot, ["bar", "jar", "crate", "mug", "soap"], ["mug", "jar", "soap", "crate", "bar"])
    assert result.success, result.message
    assert sorted(result.objects_in_box) == sorted(robot.world.scene.names)
    assert max(watch.moved.values()) < 0.01, watch.moved
    # the bar was taken after the jar, the one that hid it
    ended = {e.object: e.sim_time for e in result.events if e.action.startswith("lift") and e.status == "success"}
    assert ended["jar"] < ended["bar"]


def test_ten_objects_of_a_random_scene_all_go_into_the_box():
    rs = random_scene(1001, objects=10)
    result = run_mission(rs.scene, rs.demonstrations)
    assert result.success, result.message
    assert sorted(result.objects_in_box) == sorted(rs.scene.names)


class _Reach(skills.Skill):
    """A move of the right hand to ``target``, gripper down (the move every skill makes through ``_go``)."""

    first_phase = "start"

    def __init__(self, robot: Robot, target: np.ndarray):
        super().__init__(robot, "", "right")
        self.target, self.rot = target, top_down(0.0)

    def _start(self) -> None:
        self._go("reach", [(self.target, self.rot)], "there")

    def _there(self) -> None:
        self._succeed()


def test_a_move_that_cannot_get_to_its_target_fails_unreachable_within_a_second_not_at_the_timeout():
    robot = Robot(cleanup_world(load_scene(SCENE)))
    target = np.array([0.45, -0.2, robot.world.scene.table.height - 0.05])  # inside the table
    arm = robot.arms["right"]
    assert reach(robot.model, arm.scratch, arm.arm, [(target, top_down(0.0))], arm.q).reachable  # the IK gets there
    move = _Reach(robot, target)
    ended = None  # when the move's reference reached the target
    while move.step() is skills.Status.RUNNING:
        if ended is None and move.phase == "reach" and arm.move_done():
            ended = robot.time
        robot.tick()
    assert move.status is skills.Status.FAILURE and move.reason == "unreachable"
    assert ended is not None and robot.time - ended < 1.0
    assert robot.time - move.started < move.timeout / 2
    hand = robot.data.site_xpos[robot.world.arms["right"].site]
    assert hand[2] > robot.world.scene.table.height  # it stopped on the table, short of the target
