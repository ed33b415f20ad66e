"""Arms chosen at run time, recovery after a failed drop and the one judgement of "in the box", as simulated."""

import dataclasses
import json

import mujoco
import numpy as np
import pytest

from robot_sim import skills
from robot_sim.robot import Robot
from robot_sim.scene import load_scene, scene_from_dict
from robot_sim.skills import Status
from tasks.cleanup import DEMONSTRATIONS, SCENE, random_scene
from tasks.cleanup.arena import cleanup_world
from tasks.cleanup.mission import run_mission
from tests.tasks.mission_demos import lift_drop_demos
from ttm.demonstration import load_demonstrations
from tasks.cleanup.drop import DROP_TIMEOUT, Drop


def _mirrored(doc: dict) -> dict:
    doc = json.loads(json.dumps(doc))
    doc["box"]["centre"][1] *= -1
    for o in doc["objects"]:
        if "pose" in o:
            o["pose"] = [o["pose"][0], -o["pose"][1], -(o["pose"][2] if len(o["pose"]) > 2 else 0)]
        if "offset" in o:
            o["offset"] = [o["offset"][0], -o["offset"][1]]
    return doc


def _lifts(result) -> dict[str, str]:
    return {e.object: e.hand for e in result.events if e.action.startswith("lift") and e.status == "success"}


def test_mirrored_default_scene_succeeds_with_the_left_arm():
    doc = _mirrored(json.loads(SCENE.read_text()))
    result = run_mission(scene_from_dict(doc, "mirrored"), load_demonstrations(DEMONSTRATIONS))
    assert result.success, result.message
    assert result.completed == ("soy_milk", "cereal_bars", "rusk")
    drops = [e for e in result.events if e.action.startswith("drop") and e.status == "success"]
    assert {e.hand for e in drops} == {"left"}


def test_default_scene_is_done_by_the_arm_on_the_box_side_with_the_least_turn_of_its_wrist():
    # the left arm reaches the box on the right too, with the wrist turned a quarter, at less joint travel:
    # it took the soy milk, and the right arm then waited for it (28.7 simulated s instead of 19.6)
    result = run_mission(load_scene(SCENE), load_demonstrations(DEMONSTRATIONS))
    assert result.success, result.message
    drops = [e for e in result.events if e.action.startswith("drop") and e.status == "success"]
    assert {e.hand for e in drops} == {"right"}


def test_an_object_only_the_left_arm_reaches_is_taken_by_the_left_arm():
    doc = {
        "box": {"centre": [0.42, 0.0], "inner_size": [0.2, 0.24], "height": 0.1},
        "objects": [{"name": "tea", "size": [0.07, 0.1, 0.06], "mass": 0.2, "pose": [0.45, 0.5, 0]}],
    }
    robot = Robot(cleanup_world(scene_from_dict(doc, "left only")))
    chooser_scene = robot.world.scene
    result = run_mission(chooser_scene, lift_drop_demos(["tea"]), robot=robot)
    assert result.success, result.message
    assert _lifts(result) == {"tea": "left"}
    assert [a.reason for a in result.attempts] == [""]  # no failed try with the right arm first
    assert robot.world.in_box("tea")


def test_objects_far_left_and_far_right_are_taken_by_the_arm_on_their_side():
    doc = {
        "box": {"centre": [0.45, 0.0], "inner_size": [0.22, 0.2], "height": 0.1},
        "objects": [
            {"name": "jam", "size": [0.07, 0.1, 0.05], "mass": 0.2, "pose": [0.42, 0.42, 0]},
            {"name": "tea", "size": [0.07, 0.1, 0.06], "mass": 0.2, "pose": [0.42, -0.42, 0]},
        ],
    }
    result = run_mission(scene_from_dict(doc, "both sides"), lift_drop_demos(["jam", "tea"], ["tea", "jam"]))
    assert result.success, result.message
    assert _lifts(result) == {"jam": "left", "tea": "right"}


def test_an_arm_that_failed_unreachable_goes_after_the_other_and_is_left_out_after_two_failures():
    from robot_sim import reasons
    from tasks.cleanup.skills import UNREACHABLE_TRIES, ArmChooser

    doc = {
        "box": {"centre": [0.45, 0.0], "inner_size": [0.22, 0.2], "height": 0.1},
        "objects": [{"name": "tea", "size": [0.07, 0.1, 0.06], "mass": 0.2, "pose": [0.5, -0.22, 0]}],
    }
    chooser = ArmChooser(Robot(cleanup_world(scene_from_dict(doc, "both arms"))))
    first, second = chooser.rank("tea", True, ("right", "left")).arms  # both arms reach it
    chooser.unreachable("tea", first)  # a stall need not repeat: asked again, after the other arm
    assert chooser.rank("tea", True, ("right", "left")).arms == (second, first)
    for _ in range(UNREACHABLE_TRIES - 1):
        chooser.unreachable("tea", first)
    assert chooser.rank("tea", True, ("right", "left")).arms == (second,)
    for _ in range(UNREACHABLE_TRIES):
        chooser.unreachable("tea", second)
    choice = chooser.rank("tea", True, ("right", "left"))
    assert choice.arms == () and choice.reason == reasons.UNREACHABLE_BY_EITHER_ARM


def _move_box(robot: Robot, centre) -> None:
    """Put the box somewhere else mid-run (the world's fixture and the robot's knowledge of it)."""
    box = robot.world.body("box")
    robot.model.body_pos[box][:2] = centre
    robot.world.scene = dataclasses.replace(robot.world.scene, box=dataclasses.replace(robot.world.scene.box, centre=tuple(centre)))
    mujoco.mj_forward(robot.model, robot.data)


def test_a_drop_made_impossible_puts_the_object_back_and_frees_the_arm(robot_in_cleanup=None):
    robot = Robot(cleanup_world(scene_from_dict(json.loads(SCENE.read_text()), "cleanup")))
    start = robot.world.position("soy_milk")
    lift = skills.Lift(robot, "soy_milk")
    assert skills.run(robot, lift) is Status.SUCCESS
    hand = lift.hand
    _move_box(robot, (0.36, 0.45 if hand == "right" else -0.45))  # beyond the holding arm's reach
    drop = Drop(robot, "soy_milk")
    t0 = robot.time
    assert skills.run(robot, drop) is Status.FAILURE
    assert drop.reason == "unreachable"
    for _ in range(25):
        robot.tick()
    end = robot.world.position("soy_milk")
    assert np.linalg.norm(end[:2] - start[:2]) < 0.02 and abs(end[2] - start[2]) < 0.01  # back on the rusk
    assert robot.held == {} and not any(robot.pads_touching(hand, "soy_milk"))
    assert robot.time - t0 < DROP_TIMEOUT


def test_recovery_in_a_mission_reports_the_first_cause_never_no_free_hand():
    moved = {}

    def monitor(robot):
        if robot.held and not moved:  # the first lift has succeeded: take the box to the far left corner
            moved["at"] = robot.time
            _move_box(robot, (0.9 - 0.2, 0.5))

    scene = scene_from_dict(json.loads(SCENE.read_text()), "cleanup")
    result = run_mission(scene, load_demonstrations(DEMONSTRATIONS), on_tick=monitor, max_sim_time=60)
    reasons = [a.reason for a in result.attempts]
    assert "no free hand" not in reasons and "no free hand" not in result.message
    failed = [a for a in result.attempts if a.status == "failure" and a.reason != "not visible"]
    assert failed[0].object == "soy_milk" and failed[0].hand == "right"  # the drop the move made impossible
    assert failed[0].reason in ("unreachable", "missed the box")  # its own cause (it was let go at the box's edge)
    # the right arm no longer reaches the box: it hands the soy milk over to the left arm, which does the rest
    steps = [(e.action, e.hand) for e in result.events if e.status == "success"]
    assert ("put down soy_milk", "right") in steps and ("drop soy_milk", "left") in steps
    assert result.success, result.message


def test_a_pile_rising_above_the_rim_is_in_the_box():
    doc = {
        "box": {"centre": [0.4, -0.3], "inner_size": [0.2, 0.2], "height": 0.06},
        "objects": [
            {"name": "a", "size": [0.12, 0.12, 0.05], "mass": 0.2, "pose": [0.45, 0.2, 0]},
            {"name": "b", "size": [0.1, 0.1, 0.05], "mass": 0.2, "pose": [0.45, 0.0, 0]},
            {"name": "c", "size": [0.1, 0.1, 0.05], "mass": 0.2, "pose": [0.6, 0.2, 0]},
        ],
    }
    world = cleanup_world(scene_from_dict(doc, "pile"))
    table = world.scene.table.height
    for name, z in (("a", 0.035), ("b", 0.09)):  # a on the bottom, b on a: its top is above the rim
        adr = world.model.jnt_qposadr[world.model.body_jntadr[world.body(name)]]
        world.data.qpos[adr : adr + 7] = [0.4, -0.3, table + z, 1, 0, 0, 0]
    world.data.qvel[:] = 0
    world.step(500)
    assert world.position("b")[2] + 0.025 > table + world.scene.box.height
    assert world.objects_in_box() == ["a", "b"]


def _one_object_in_box(size, box_height, xy):
    """A world with one object ``a`` of ``size`` put on the bottom of a 30 x 30 cm box at ``xy``, without
    velocity; returns the world, the object's body and its first dof."""
    doc = {
        "box": {"centre": [0.4, -0.3], "inner_size": [0.3, 0.3], "height": box_height},
        "objects": [{"name": "a", "size": list(size), "mass": 0.3, "pose": [0.45, 0.2, 0]}],
    }
    world = cleanup_world(scene_from_dict(doc, "one object"))
    body = world.body("a")
    adr = world.model.jnt_qposadr[world.model.body_jntadr[body]]
    world.data.qpos[adr : adr + 7] = [*xy, world.scene.table.height + world.scene.box.wall + size[2] / 2 + 0.001, 1, 0, 0, 0]
    world.data.qvel[:] = 0
    return world, body, world.model.jnt_dofadr[world.model.body_jntadr[body]]


def test_an_object_sliding_over_the_box_bottom_is_in_the_box_only_once_it_is_still():
    world, _, dof = _one_object_in_box((0.06, 0.06, 0.05), 0.06, (0.34, -0.3))
    world.data.qvel[dof] = 0.5  # sliding towards the far wall
    world.step(2)
    sliding = world.objects_in_box()
    start = world.position("a")
    world.step(1000)
    assert not sliding and np.linalg.norm(world.position("a") - start) > 0.01  # it was moving, and inside
    assert world.still("a") and world.objects_in_box() == ["a"]


def test_an_object_rocking_after_a_knock_stays_in_the_box_and_one_knocked_out_leaves_it():
    world, body, dof = _one_object_in_box((0.06, 0.1, 0.22), 0.1, (0.4, -0.3))
    world.step(500)
    assert world.objects_in_box() == ["a"]
    seen = []
    for i in range(300):
        world.data.xfrc_applied[body, 3] = 0.3 if i < 10 else 0.0  # a knock about x for 20 ms: it rocks on its edge
        world.step(2)
        seen.append((world.still("a"), world.objects_in_box() == ["a"]))
    assert sum(not still for still, _ in seen) > 20 and all(inside for _, inside in seen)
    assert world.still("a")
    world.data.qvel[dof : dof + 3] = [0.0, 1.2, 1.5]  # thrown over the wall: out as soon as it leaves
    world.step(2)
    assert not world.objects_in_box()
    world.step(2000)
    assert world.still("a") and not world.objects_in_box() and world.position("a")[1] > -0.3 + 0.15 + world.scene.box.wall


def test_a_mission_judges_an_object_rocking_after_a_knock_by_where_it_settles():
    # random scene 723564392 (2 objects; record 233 of the 1,000-scene sweep): the hand going home after the
    # second drop grazes the first object, a 22 cm box standing in a 10.6 cm box, which rocks and settles
    # where it was; the mission ended while it rocked and judged it out ("all 2 subtasks done", success false)
    rs = random_scene(723564392, objects=2)
    result = run_mission(rs.scene, rs.demonstrations)
    assert result.success and set(result.objects_in_box) == set(rs.scene.names)


def test_a_drop_that_misses_is_not_done_and_a_mission_never_reports_all_done_with_an_object_out(monkeypatch):
    # The first drop of the default mission is sent beside the box (on the table, 6 cm past its far wall):
    # the released object does not rest in the box, so the drop fails 'missed the box', the selector does
    # not count the subtask done, and the object is lifted again from where it landed and dropped in.
    first, candidates = [], Drop.candidates

    def beside_the_box(self, gripper_yaw):
        places = candidates(self, gripper_yaw)
        if first or not places:
            return places
        first.append(self.object)
        box = self.robot.world.scene.box
        release = np.array([box.centre[0] + box.inner_size[0] / 2 + box.wall + 0.06, box.centre[1], places[0].release[2]])
        return [dataclasses.replace(places[0], release=release)]

    monkeypatch.setattr(Drop, "candidates", beside_the_box)
    scene = load_scene(SCENE)
    result = run_mission(scene, load_demonstrations(DEMONSTRATIONS))
    missed = [a for a in result.history if a.child == first[0]]
    assert [(a.status, a.reason) for a in missed[:2]] == [("failure", "missed the box"), ("success", "")]
    assert result.success, result.message
    assert set(result.objects_in_box) == set(scene.names)


def _touching(a: set[int], b: set[int], times: list[float]):
    """An ``on_tick`` observer that records the simulated times at which a geom of ``a`` touches one of ``b``."""
    def watch(r):
        for g1, g2 in r.data.contact.geom[: r.data.ncon]:
            if (g1 in a and g2 in b) or (g2 in a and g1 in b):
                times.append(r.time)

    return watch


def _arm_contacts(robot) -> int:
    """Contacts between a geom of the right arm and one of the left arm now."""
    model, data = robot.model, robot.data
    right, left = robot.world.arms["right"].bodies, robot.world.arms["left"].bodies
    n = 0
    for g1, g2 in data.contact.geom[: data.ncon]:
        b1, b2 = model.geom_bodyid[g1], model.geom_bodyid[g2]
        n += (b1 in right and b2 in left) or (b1 in left and b2 in right)
    return n


def test_one_subtask_at_a_time_the_idle_arm_moves_out_of_the_way_of_the_arm_reaching_across():
    # random scene 2011 of the generator of 2026-12-18, two of its objects: the left arm clears the tissues,
    # then the glue, which only the right arm reaches, goes into the box in front of the left shoulder; the
    # right hand's way there passes where the parked left arm hangs (before: it pushed on the left upper
    # arm and the glue slipped out of the fingers)
    doc = {
        "box": {"centre": [0.307, 0.341], "inner_size": [0.2761, 0.4418], "height": 0.126},
        "objects": [
            {"name": "tissues", "size": [0.0775, 0.1153, 0.1865], "mass": 1.04, "pose": [0.6481, 0.4263, -91.9]},
            {"name": "glue", "size": [0.1003, 0.0419, 0.0247], "mass": 0.058, "pose": [0.2481, -0.3577, -121.8]},
        ],
    }
    robot = Robot(cleanup_world(scene_from_dict(doc, "across")))
    touching = []
    result = run_mission(robot.world.scene, lift_drop_demos(["tissues", "glue"]), robot=robot,
                         on_tick=lambda r: touching.append(_arm_contacts(r)))
    assert result.success, result.message
    assert _lifts(result) == {"tissues": "left", "glue": "right"}
    assert [e.reason for e in result.events] == ["", "", "", ""]  # nothing slipped, nothing failed
    assert robot.world.in_box("glue") and robot.world.in_box("tissues")
    assert sum(touching) == 0  # the arms never touched, as simulated


def test_two_objects_fit_side_by_side_where_the_walls_lie_beside_the_fingers_not_across_them():
    # a box 30 cm long inside; two objects 13 cm long, gripped across their 6 cm side (fingers closing along
    # y): end to end they need 13 + 1 + 13 cm plus what the walls at both ends need, where no pad goes down
    # (before: 2.5 cm at each end as across the closing direction, and the second went onto the first)
    from tasks.cleanup.drop import drop_targets
    from robot_sim.robot import Grasp

    doc = {
        "box": {"centre": [0.45, -0.3], "inner_size": [0.30, 0.15], "height": 0.1},
        "objects": [{"name": "tea", "size": [0.13, 0.06, 0.05], "mass": 0.2, "pose": [0.45, 0.1, 0]}],
    }
    robot = Robot(cleanup_world(scene_from_dict(doc, "end to end")))
    box, table = robot.world.scene.box, robot.world.scene.table
    floor = table.height + box.wall
    first = drop_targets(robot, Grasp("jam", 0.03, 0.05, np.zeros(3), (0.13, 0.06, 0.05), "box", 0.0, 0.06), 0.0)[0]
    robot.placed.append(first.footprint)  # as if the jam lay there
    second = drop_targets(robot, Grasp("tea", 0.03, 0.05, np.zeros(3), (0.13, 0.06, 0.05), "box", 0.0, 0.06), 0.0)
    assert second, "no place left"
    assert second[0].footprint[2] < floor + 0.05 + 0.02  # on the box bottom (released just above it), not on the jam
    assert abs(second[0].release[0] - first.release[0]) >= 0.13 - 1e-9  # end to end along x


def test_a_box_only_a_little_longer_than_the_object_takes_it_with_the_walls_beside_the_fingers_close():
    # 10 cm long, gripped across its 6 cm side; the box's inner length is 13 cm: 1.5 cm each side, less than
    # the open pads need across the closing direction, more than they need along it (no pad goes down there)
    doc = {
        "box": {"centre": [0.45, -0.3], "inner_size": [0.13, 0.3], "height": 0.1},
        "objects": [{"name": "tea", "size": [0.10, 0.06, 0.05], "mass": 0.2, "pose": [0.45, 0.0, 0]}],
    }
    robot = Robot(cleanup_world(scene_from_dict(doc, "narrow box")))
    walls = {robot.model.geom(n).id for n in ("box_front", "box_back", "box_left", "box_right")}
    pads = {p for s in ("right", "left") for p in robot.world.arms[s].pads}
    touched: list[float] = []
    result = run_mission(robot.world.scene, lift_drop_demos(["tea"]), robot=robot, on_tick=_touching(walls, pads, touched))
    assert result.success, result.message
    assert robot.world.in_box("tea")
    assert touched == []  # no pad touched a wall, as simulated


def test_a_grasp_whose_hand_would_land_on_the_box_rim_is_not_tried():
    # a low object 8 cm from the box wall at a diagonal yaw (random scene 2039 of the generator of
    # 2026-12-20 09:00): either way the fingers may close, the 25 cm palm lies over the 10 cm high wall
    # below its top; before, the arm went down, the hand stalled on the rim and the lift failed unreachable
    doc = {
        "box": {"centre": [0.434, -0.143], "inner_size": [0.5316, 0.3323], "height": 0.102},
        "objects": [{"name": "lentils", "size": [0.0438, 0.0336, 0.0313], "mass": 0.05, "pose": [0.4611, 0.1058, -146.3]}],
    }
    robot = Robot(cleanup_world(scene_from_dict(doc, "by the wall")))
    model = robot.model
    box = {model.geom(n).id for n in ("box_front", "box_back", "box_left", "box_right", "box_bottom")}
    arms = {g for s in ("right", "left") for g in range(model.ngeom) if model.geom_bodyid[g] in robot.world.arms[s].bodies}
    touched: list[float] = []
    result = run_mission(robot.world.scene, lift_drop_demos(["lentils"]), robot=robot, on_tick=_touching(box, arms, touched))
    assert not result.success
    assert {a.reason for a in result.attempts} == {"unreachable by either arm"}  # at once, one clear reason
    assert touched == []  # no arm touched the box, as simulated


def test_a_lift_is_granted_only_when_its_drop_keeps_clear_of_the_idle_arm_too():
    # random scene 959577520 (3 objects): the right arm reaches across for the candle, the left arm, idle, was
    # sent aside clear of that lift but not of its drop; the lift was granted, and the drop then waited for
    # the left arm with the candle in the hand, and gave up. Now the lift waits (and gives up) before the
    # candle leaves the table: no drop of it starts that cannot go on.
    rs = random_scene(959577520, objects=3)
    result = run_mission(rs.scene, rs.demonstrations)
    # (the left arm, which lifts it, now hands it over to the right arm: a put-down, then the right's drop)
    candle = [e for e in result.events if e.object == "candle"]
    lifted = [e for e in candle if e.action == "lift candle" and e.status == "success"]
    let_go = [e for e in candle if e.action in ("drop candle", "put down candle")]
    assert [e.hand for e in let_go] == [e.hand for e in lifted]  # each arm that lifted it let it go itself
    assert all(e.status == "success" for e in let_go), let_go
    assert result.success, result.message


@pytest.mark.parametrize("seed, objects, stack", [(2060182557, 6, ("soap", "tea", "chips")), (1769530655, 8, ("can", "tea", "napkins"))])
def test_an_idle_arm_sent_aside_goes_over_a_stack_not_through_it(seed, objects, stack):
    # random scene 2060182557 (6 objects): the right arm, idle after its drop, was sent aside for the left
    # arm's lift on a straight line that crossed the soap-tea-chips stack at the chips' height: the pads
    # knocked the stack down, the chips fell off the table and the mission ended 'not visible'. The way
    # aside now goes over what lies under it. In random scene 1769530655 (8 objects) that way to the first
    # yield posture came too near the other arm, and the straight way to it knocked the can-tea-napkins stack
    # down: the ways over what lies below, to any yield posture, come before a straight one.
    rs = random_scene(seed, objects=objects)
    track: list[tuple[float, np.ndarray]] = []
    result = run_mission(rs.scene, rs.demonstrations,
                         on_tick=lambda robot: track.append((robot.time, np.array([robot.world.position(n) for n in stack]))))
    assert result.success, result.message
    begun = min(a.start_time for a in result.history if a.child in stack)  # its first subtask begins
    before = [pos for t, pos in track if t < begun]
    assert begun > 10.0 and len(before) > 400  # the other arm's lift and the way aside came first
    assert max(float(np.linalg.norm(pos - before[0], axis=1).max()) for pos in before) < 0.01


def test_of_two_arms_the_one_whose_drop_goes_lower_into_the_box_takes_the_object():
    # random scene 152675979 (3 objects): the 18 cm juice stands on the right, the box on the left, where the
    # 20 cm candle already lies. The right arm, cheaper to the juice, reached no place on the bottom beside
    # the candle, only the candle's top: the juice stood on it, high above the rim, and the zwieback found no place
    # left ('unreachable by either arm'). The left arm reaches the bottom beside the candle.
    rs = random_scene(152675979, objects=3)
    robot = Robot(cleanup_world(rs.scene))
    result = run_mission(rs.scene, rs.demonstrations, robot=robot)
    assert result.success, result.message
    assert [a.hand for a in result.attempts if a.object == "juice" and a.status == "success"] == ["left"]
    juice, bottom = robot.data.xpos[robot.world.body("juice")], rs.scene.table.height + rs.scene.box.wall
    assert abs(juice[2] - rs.scene.object("juice").size[2] / 2 - bottom) < 0.005  # on the box's bottom


def test_an_arm_parked_beside_the_torso_goes_by_way_of_its_ready_posture_when_it_cannot_rise_there():
    # random scene 1136: the left arm, parked beside the torso after dropping a 25 cm vase, found no posture
    # for the rise above its park posture over the vase (the approach climbs before it crosses), though it
    # reached the mug from its ready posture; the right arm could not lift the mug at all: deadlock. Now the
    # lift goes by way of the ready posture, raised as high as the straight line there needs.
    from robot_sim.skills import lift_path, plan_lift

    doc = {"box": {"centre": [0.567, 0.361], "inner_size": [0.26, 0.2], "height": 0.088},
           "objects": [{"name": "mug", "size": [0.075, 0.07, 0.04], "mass": 0.05, "pose": [0.487, -0.155, -1.3]},
                       {"name": "vase", "shape": "cylinder", "size": [0.053, 0.053, 0.25], "mass": 0.05, "pose": [0.4, 0.22, 0]}]}
    robot = Robot(cleanup_world(scene_from_dict(doc, "vase beside the park posture")))
    mug = robot.look("mug")
    path = lift_path(robot, "left", plan_lift(robot, mug), mug)
    assert path is not None and path.detour
    ready = robot.arms["left"].pose_of(robot.arms["left"].arm.rest)[0]
    assert np.allclose(path.poses[0][0][:2], ready[:2]) and path.poses[0][0][2] > 0.75 + 0.25  # over the vase
    vase = robot.world.position("vase").copy()
    lift = skills.Lift(robot, "mug", "left")
    assert skills.run(robot, lift) is Status.SUCCESS
    assert robot.holding("left", "mug") and not robot.supported("mug")
    assert np.linalg.norm(robot.world.position("vase") - vase) < 0.01  # the straight line kept clear of it



def test_arm_choice_takes_an_arm_that_lifts_directly_before_a_cheaper_one_that_needs_the_detour(monkeypatch):
    # random scene 1032 as drawn at 5fb5fc1: ranked level, the detour by way of the ready posture made the right
    # arm, cheaper, the choice for the 22.5 cm jam; its lift failed and knocked the jam over (`too wide`).
    import tasks.cleanup.skills as cleanup_skills
    from tasks.cleanup.doable import Clearing

    doc = {"box": {"centre": [0.45, 0.0], "inner_size": [0.22, 0.2], "height": 0.1},
           "objects": [{"name": "tea", "size": [0.07, 0.1, 0.06], "mass": 0.2, "pose": [0.5, -0.22, 0]}]}
    chooser = cleanup_skills.ArmChooser(Robot(cleanup_world(scene_from_dict(doc, "both arms"))))
    answers = {"right": Clearing("right", True, 1.0, np.zeros(7), detour=True), "left": Clearing("left", True, 3.0, np.zeros(7))}
    monkeypatch.setattr(cleanup_skills, "pick_and_drop", lambda robot, side, obs, drops=True: answers[side])
    assert chooser.rank("tea", True, ("right", "left")).arms == ("left", "right")
    answers["right"] = Clearing("right", True, 1.0, np.zeros(7))
    assert chooser.rank("tea", True, ("right", "left")).arms == ("right", "left")
