"""Both arms at once, as simulated: ``run_mission(concurrent=True)`` (``ttm mission cleanup --concurrent``) and a
bimanual subtask with ``hold`` (issue 8: two arms at once, the bimanual demonstration)."""

import json

import pytest

from robot_sim.arm import SIDES
from robot_sim.robot import Robot
from robot_sim.scene import scene_from_dict
from tasks.cleanup import SCENE
from tasks.cleanup.arena import cleanup_world
from tasks.cleanup.mission import run_mission
from tasks.cli import main
from tests.tasks.mission_demos import lift_drop_demos
from tests.tasks.monitor import Monitor
from ttm.demonstration import Demonstration, Segment, save_demonstrations


def _handled(result, start: float) -> list[tuple[float, float, str, str]]:
    """(start, end, arm, object) of every attempt that moved an arm, in mission time from ``start``."""
    hands = {(a.subtask, a.sim_time): (a.hand, a.object) for a in result.attempts}
    out = []
    for h in result.history:
        hand, obj = hands.get((h.child, h.end_time), (None, None))
        if hand is not None:
            out.append((h.start_time + start, h.end_time + start, hand, obj))
    return out


@pytest.fixture(scope="module")
def concurrent_run():
    doc = json.loads(SCENE.read_text())
    doc["objects"] += [  # two free objects, one towards each arm
        {"name": "tea", "size": [0.07, 0.1, 0.06], "mass": 0.2, "pose": [0.30, 0.18, 0]},
        {"name": "jam", "size": [0.07, 0.07, 0.08], "mass": 0.2, "pose": [0.62, -0.22, 0]},
    ]
    orders = [["soy_milk", "cereal_bars", "rusk", "tea", "jam"], ["tea", "soy_milk", "jam", "rusk", "cereal_bars"],
              ["jam", "tea", "cereal_bars", "soy_milk", "rusk"], ["cereal_bars", "jam", "soy_milk", "tea", "rusk"],
              ["soy_milk", "tea", "rusk", "jam", "cereal_bars"]]
    robot = Robot(cleanup_world(scene_from_dict(doc, "default scene and two free objects")))
    monitor = Monitor(robot)
    start = robot.time
    result = run_mission(robot.world.scene, lift_drop_demos(*orders), robot=robot, on_tick=monitor, concurrent=True)
    return result, monitor, start


def test_concurrent_mission_succeeds_with_both_arms_working_at_once(concurrent_run):
    result, _, start = concurrent_run
    assert result.success, result.message
    assert sorted(result.objects_in_box) == ["cereal_bars", "jam", "rusk", "soy_milk", "tea"]
    assert result.constraint_violations == ()
    spans = {arm: [(s, e) for s, e, a, _ in _handled(result, start) if a == arm] for arm in SIDES}
    assert spans["right"] and spans["left"]
    overlap = max(min(e1, e2) - max(s1, s2) for s1, e1 in spans["right"] for s2, e2 in spans["left"])
    assert overlap > 1.0, spans  # seconds during which both arms had an attempt under way


def test_concurrent_arms_never_touch_each_other_or_another_arms_object(concurrent_run):
    result, monitor, start = concurrent_run
    assert monitor.arm_contacts == []
    assert monitor.closest > 0.0  # not even the geoms of links that do not collide overlap
    handled = _handled(result, start)
    settle = 0.6  # the fingers open around a released object for a moment after its attempt ended
    strays = {(round(t, 2), arm, obj) for t, arm, obj in monitor.touches
              if not any(arm == a and obj == o and s <= t <= e + settle for s, e, a, o in handled)}
    assert monitor.touches and not strays, sorted(strays)[:10]


def test_the_physics_steps_once_per_control_tick_however_many_skills_run(concurrent_run):
    result, monitor, _ = concurrent_run
    steps = monitor.robot.steps_per_tick
    # one control tick of physics after every tree tick while the tree runs, none after its last tick, and
    # the settling ticks after the end
    assert monitor.per_tick.count(steps) == len(monitor.per_tick) - 1 and monitor.per_tick.count(0) == 1
    assert monitor.per_tick.index(0) == result.ticks - 1


def _bimanual_demo(k: int, shift: float) -> Demonstration:
    """The left hand holds the bowl while the right lifts the cup and drops it into the box; then the bowl
    is dropped too."""
    return Demonstration(f"bimanual_{k}", {
        "left": (Segment(0.0, 7.0 + shift, "hold", "bowl"), Segment(7.0 + shift, 9.0 + shift, "drop", "bowl")),
        "right": (Segment(1.0 + shift, 3.0 + shift, "lift", "cup"), Segment(3.0 + shift, 6.0, "drop", "cup")),
    })


def test_a_bimanual_demonstration_runs_as_a_bimanual_subtask_holding_the_bowl_throughout():
    doc = {"box": {"centre": [0.5, 0.0], "inner_size": [0.26, 0.22], "height": 0.1},
           "objects": [{"name": "bowl", "shape": "cylinder", "size": [0.12, 0.12, 0.06], "mass": 0.2, "pose": [0.38, 0.36, 0]},
                       {"name": "cup", "shape": "cylinder", "size": [0.07, 0.07, 0.09], "mass": 0.15, "pose": [0.38, -0.36, 0]}]}
    robot = Robot(cleanup_world(scene_from_dict(doc, "bowl and cup")))
    monitor = Monitor(robot)
    ticks = []

    def record(r: Robot) -> None:
        monitor(r)  # in the hand: both pads of an arm on it, and it touches nothing but the robot
        ticks.append((r.time, {side: r.holding(side, "bowl") for side in SIDES}, r.supported("bowl")))

    demos = [_bimanual_demo(k, s) for k, s in enumerate((0.0, 0.2, -0.15, 0.1))]
    result = run_mission(robot.world.scene, demos, robot=robot, on_tick=record)

    (subtask,) = result.structure.subtasks
    assert subtask.kind == "bimanual" and set(subtask.threads) == {("hold bowl", "drop bowl"), ("lift cup", "drop cup")}
    assert result.success, result.message
    assert sorted(result.objects_in_box) == ["bowl", "cup"]
    ended = {e.action: e for e in result.events if e.status == "success"}
    holder = ended["hold bowl"].hand
    assert holder != ended["lift cup"].hand  # two arms, chosen at run time
    # the cup's transport: from the end of its lift (off the table) to the end of its drop (released, retreated)
    during = [t for t in ticks if ended["lift cup"].sim_time <= t[0] <= ended["drop cup"].sim_time]
    assert len(during) > 50
    assert all(held[holder] and not supported for _, held, supported in during)
    assert ended["drop bowl"].sim_time > ended["drop cup"].sim_time
    assert monitor.arm_contacts == [] and monitor.closest > 0.0


def test_cli_concurrent_runs_both_arms_and_says_so(tmp_path, capsys):
    doc = json.loads(SCENE.read_text())
    doc["objects"] = [o for o in doc["objects"] if o["name"] != "soy_milk" and o["name"] != "cereal_bars"]
    doc["objects"].append({"name": "tea", "size": [0.07, 0.1, 0.06], "mass": 0.2, "pose": [0.30, 0.18, 0]})
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(doc))
    demos = tmp_path / "demos.json"
    save_demonstrations(lift_drop_demos(["rusk", "tea"], ["tea", "rusk"]), demos)
    assert main(["mission", "cleanup", "--scene", str(scene), "--demos", str(demos), "--concurrent", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["success"] and sorted(doc["objects_in_box"]) == ["rusk", "tea"]
    (rusk,) = [h for h in doc["history"] if h["child"] == "rusk"]
    (tea,) = [h for h in doc["history"] if h["child"] == "tea"]
    assert min(rusk["end_time"], tea["end_time"]) > max(rusk["start_time"], tea["start_time"])  # at once
    assert {a["hand"] for a in doc["attempts"]} == {"left", "right"}
