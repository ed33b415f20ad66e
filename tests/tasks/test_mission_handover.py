"""Hand-overs, as simulated: an object that only one arm lifts, for a box that only the other arm reaches, is
put down on the table by the first and lifted and dropped by the second (:mod:`tasks.cleanup.handover`)."""

import numpy as np

from robot_sim.robot import Robot
from robot_sim.scene import scene_from_dict
from tasks.cleanup.arena import cleanup_world
from tasks.cleanup.handover import RELAY_RADIUS, plan_relay
from tasks.cleanup.mission import run_mission
from tests.tasks.mission_demos import lift_drop_demos
from tests.tasks.monitor import Monitor

#: The tea lies far right, where only the right arm reaches; the box far left, where only the left does.
APART = {
    "box": {"centre": [0.42, 0.45], "inner_size": [0.2, 0.2], "height": 0.1},
    "objects": [{"name": "tea", "size": [0.07, 0.1, 0.06], "mass": 0.2, "pose": [0.42, -0.55, 0]}],
}


def test_an_object_one_arm_lifts_for_a_box_only_the_other_reaches_is_handed_over():
    robot = Robot(cleanup_world(scene_from_dict(APART, "too far apart")))
    monitor, track = Monitor(robot), []

    def watch(r: Robot) -> None:
        monitor(r)
        track.append((r.time, r.world.position("tea").copy()))

    said: set[str] = set()
    result = run_mission(robot.world.scene, lift_drop_demos(["tea"]), robot=robot, on_tick=watch,
                         on_record=lambda record: said.update(b["message"] for b in record["behaviours"].values()))
    assert result.success, result.message
    assert any(m.startswith("drop tea: put down by the right arm") for m in said), said  # the tree says so
    assert any(m.startswith("drop tea: lift by the left arm") for m in said), said
    assert robot.world.in_box("tea")
    assert [(a.status, a.hand) for a in result.attempts] == [("success", "left")]  # one attempt, no failure
    steps = [(e.action, e.hand, e.status) for e in result.events]
    assert steps == [("lift tea", "right", "success"), ("put down tea", "right", "success"),
                     ("lift tea", "left", "success"), ("drop tea", "left", "success")]
    # between the put-down and the other arm's lift the tea rests on the table, between the two arms
    put, lift = result.events[1].sim_time, result.events[2].sim_time
    resting = [p for t, p in track if put <= t <= min(put + 1.0, lift)]
    table = robot.world.scene.table.height
    assert resting and all(abs(p[2] - (table + 0.03)) < 0.005 for p in resting)
    middle = np.mean([a.pose_of(a.arm.rest)[0][:2] for a in robot.arms.values()], axis=0)
    assert np.linalg.norm(resting[-1][:2] - middle) <= RELAY_RADIUS + 0.01
    assert monitor.arm_contacts == []
    assert {arm for _, arm, obj in monitor.touches if obj == "tea"} == {"right", "left"}


def test_a_relay_keeps_off_the_objects_on_the_table_and_without_a_free_spot_the_object_fails_at_once():
    doc = {**APART, "objects": [*APART["objects"],  # a tray covers the middle of the table
                                {"name": "tray", "size": [0.45, 0.6, 0.02], "mass": 1.0, "pose": [0.42, -0.02, 0]}]}
    robot = Robot(cleanup_world(scene_from_dict(doc, "no free spot")))
    assert plan_relay(robot, robot.look("tea"), "right") is None
    result = run_mission(robot.world.scene, lift_drop_demos(["tea"]), robot=robot)
    assert not result.success and result.message.startswith("deadlock")
    assert {a.reason for a in result.attempts} == {"unreachable by either arm"}
    assert not any(e.action.startswith("lift") for e in result.events)  # no arm ever moved for it


def test_a_relay_lies_on_free_table_that_both_arms_reach():
    robot = Robot(cleanup_world(scene_from_dict(APART, "too far apart")))
    relay = plan_relay(robot, robot.look("tea"), "right")
    assert relay is not None and (relay.giver, relay.taker) == ("right", "left")
    x, y, z = relay.target.release
    assert robot.world.scene.table.height < z < robot.world.scene.table.height + 0.1
    assert robot.top_under(((x, y), (0.17, 0.2), 0.0), exclude="tea") == robot.world.scene.table.height
    assert plan_relay(robot, robot.look("tea"), "left") is None  # the left arm does not lift it


def test_a_hand_over_in_a_concurrent_mission_takes_the_other_arm_only_when_its_thread_is_done():
    doc = {**APART, "objects": [*APART["objects"], {"name": "jam", "size": [0.07, 0.07, 0.08], "mass": 0.2, "pose": [0.6, 0.15, 0]}]}
    robot = Robot(cleanup_world(scene_from_dict(doc, "apart, and a jam the left arm takes")))
    monitor = Monitor(robot)
    result = run_mission(robot.world.scene, lift_drop_demos(["tea", "jam"], ["jam", "tea"]), robot=robot,
                         on_tick=monitor, concurrent=True)
    assert result.success, result.message
    assert set(robot.world.objects_in_box()) == {"tea", "jam"}
    jam_done = next(e.sim_time for e in result.events if e.action == "drop jam")
    taken = next(e for e in result.events if e.action == "lift tea" and e.hand == "left")
    assert taken.sim_time > jam_done  # the left arm went on with the tea only once its own thread had ended
    assert ("put down tea", "right") in [(e.action, e.hand) for e in result.events]
    assert monitor.arm_contacts == []


def test_when_each_arm_that_clears_an_object_has_failed_at_it_the_thread_hands_it_over():
    from tasks.cleanup.skills import ArmChooser

    doc = {"box": {"centre": [0.45, 0.0], "inner_size": [0.22, 0.2], "height": 0.1},
           "objects": [{"name": "tea", "size": [0.07, 0.1, 0.06], "mass": 0.2, "pose": [0.5, -0.22, 0]}]}
    chooser = ArmChooser(Robot(cleanup_world(scene_from_dict(doc, "both arms"))))
    first, second = chooser.rank("tea", True, ("right", "left")).arms
    chooser.unreachable("tea", first)
    assert chooser.rank("tea", True, ("right", "left")).arms == (second, first) and "tea" not in chooser.relays
    chooser.unreachable("tea", second)  # both tried it and failed: one lifts it, the other drops it
    (giver,) = chooser.rank("tea", True, ("right", "left")).arms
    relay = chooser.relays["tea"]
    assert (relay.giver, relay.taker) == (giver, {"right": "left", "left": "right"}[giver])


def test_an_object_the_far_arm_fails_to_clear_past_the_idle_arm_is_handed_over_to_it():
    # random scene 1056 (2 objects): only the left arm lifts the honey, far out on the left; its drop into the
    # box near the right arm's park posture, across in front of the right shoulder, leaves no yield posture of
    # the right arm clear, and the lift gave up `unreachable` three times. Now the third try hands it over.
    doc = {"box": {"centre": [0.263, -0.191], "inner_size": [0.2, 0.26], "height": 0.09},
           "objects": [{"name": "crackers", "size": [0.159, 0.084, 0.238], "mass": 2.187, "pose": [0.4814, 0.2529, -43.9]},
                       {"name": "honey", "shape": "cylinder", "size": [0.038, 0.038, 0.111], "mass": 0.098, "pose": [0.6922, 0.1986, 0]}]}
    robot = Robot(cleanup_world(scene_from_dict(doc, "honey far out")))
    result = run_mission(robot.world.scene, lift_drop_demos(["honey", "crackers"]), robot=robot)
    assert result.success, result.message
    assert set(robot.world.objects_in_box()) == {"crackers", "honey"}
    honey = [(e.action, e.hand, e.status) for e in result.events if e.object == "honey" and e.status == "success"]
    assert honey[-3:] == [("put down honey", "left", "success"), ("lift honey", "right", "success"), ("drop honey", "right", "success")]
