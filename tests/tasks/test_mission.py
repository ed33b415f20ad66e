"""The clean-up mission end to end on the simulated robot (issue 5, section 4 acceptance)."""

import json
import random

import pytest

from robot_sim.perception import HeadCamera
from robot_sim.scene import load_scene
from robot_sim.skills import LOOK_TIME
from tasks.cleanup import DEMONSTRATIONS, HERE, SCENE
from tasks.cleanup.arena import cleanup_world
from tasks.cleanup.mission import jitter, run_mission
from ttm.demonstration import load_demonstrations

FIVE = HERE / "examples" / "five_objects"


@pytest.fixture(scope="module")
def default_demos():
    return load_demonstrations(DEMONSTRATIONS)


def never_lifted_under(bottom: str, top: str):
    """A tick monitor recording every tick at which ``bottom`` is off its start height while ``top`` is not in the box."""
    state = {"z0": None, "violations": []}

    def check(robot) -> None:
        z = robot.world.position(bottom)[2]
        if state["z0"] is None:
            state["z0"] = z
        if z > state["z0"] + 0.02 and not robot.world.in_box(top):
            state["violations"].append(round(robot.time, 2))

    return state, check


def test_default_mission_clears_the_milk_when_the_cereal_bars_are_hidden(default_demos):
    state, monitor = never_lifted_under("rusk", "soy_milk")
    result = run_mission(load_scene(SCENE), default_demos, on_tick=monitor)

    assert result.structure.precedence_graph(names=True).edges == {("soy_milk", "rusk")}
    first, *rest = result.attempts
    assert (first.subtask, first.status, first.reason) == ("cereal_bars", "failure", "not visible")
    assert [(a.subtask, a.status) for a in rest] == [("soy_milk", "success"), ("cereal_bars", "success"), ("rusk", "success")]
    assert result.completed == ("soy_milk", "cereal_bars", "rusk")
    assert result.success and sorted(result.objects_in_box) == ["cereal_bars", "rusk", "soy_milk"]
    assert result.constraint_violations == ()
    assert state["violations"] == [] and state["z0"] is not None
    lifts = [e for e in result.events if e.action == "lift rusk"]
    assert [e.status for e in lifts] == ["success"]  # never even tried while the milk lay on it


def test_synthetic_demonstrations_alone_plan_the_demonstrated_order_and_deadlock():
    synthetic = [d for d in load_demonstrations(DEMONSTRATIONS) if d.name.startswith("synthetic")]
    assert len(synthetic) == 9
    result = run_mission(load_scene(SCENE), synthetic)

    graph = result.structure.precedence_graph(names=True)
    assert set(graph.edges) == {("cereal_bars", "soy_milk"), ("soy_milk", "rusk")}
    assert result.attempts[0].subtask == "cereal_bars" and result.attempts[0].reason == "not visible"
    assert {a.subtask for a in result.attempts} == {"cereal_bars"}
    # each attempt looks for the bars for a moment: the three failures are spread in simulated time
    times = [a.sim_time for a in result.attempts]
    assert times[0] == pytest.approx(LOOK_TIME, abs=0.01)
    assert all(later - earlier >= LOOK_TIME - 1e-6 for earlier, later in zip(times, times[1:])), times
    assert not result.success and result.message.startswith("deadlock")
    assert "cereal_bars failed 3 times (not visible)" in result.message
    assert result.completed == () and result.objects_in_box == ()


def test_a_five_object_user_scene_with_its_own_demonstrations():
    scene = load_scene(FIVE / "scene.json")
    state, monitor = never_lifted_under("crackers", "tea")
    result = run_mission(scene, load_demonstrations(FIVE / "demonstrations"), on_tick=monitor)

    assert set(result.structure.precedence_graph(names=True).edges) == {("tea", "crackers")}
    assert (result.attempts[0].subtask, result.attempts[0].reason) == ("jam", "not visible")
    done = list(result.completed)
    assert done.index("tea") < done.index("jam") and done.index("tea") < done.index("crackers")
    assert result.success and sorted(result.objects_in_box) == sorted(scene.names)
    assert state["violations"] == []


@pytest.mark.parametrize("seed", [3, 11])
def test_jittered_default_missions_succeed(default_demos, seed):
    """Two full missions here; ``python -m benchmarks --only mission`` runs all 20 seeds."""
    result = run_mission(jitter(load_scene(SCENE), seed), default_demos)
    assert result.success, result.message
    assert result.completed == ("soy_milk", "cereal_bars", "rusk")


def test_the_occlusion_holds_for_all_20_jitter_seeds():
    """The perception premise of the mission for every seed of the sweep: hidden bars, visible milk and rusk."""
    base = load_scene(SCENE)
    for seed in range(20):
        world = cleanup_world(jitter(base, seed), settle=0.02)
        camera = HeadCamera(world.model)
        seen = {n: camera.observe(world.data, n).visible for n in base.names}
        assert seen == {"rusk": True, "soy_milk": True, "cereal_bars": False}, seed


def test_jitter_is_reproducible_and_none_keeps_the_scene():
    base = load_scene(SCENE)
    a, b = jitter(base, 5), jitter(base, 5)
    assert a.placements() == b.placements() != base.placements()
    assert jitter(base, None) is base
    rng_check = base.jittered(random.Random(5), 0.01)
    assert rng_check.placements() == a.placements()


def test_violations_name_the_broken_constraint(default_demos):
    from tasks.cleanup.mission import learn, violations

    structure = learn(default_demos)  # soy milk before rusk
    assert violations(structure, ["soy_milk", "cereal_bars", "rusk"]) == []
    assert violations(structure, ["rusk", "soy_milk"]) == ["soy_milk before rusk"]
    assert violations(structure, ["cereal_bars", "rusk"]) == ["soy_milk before rusk"]


def test_skill_behaviours_leave_the_clock_to_the_mission_loop():
    """Two skills ticked in one tree tick (one per arm) must not advance the simulation twice."""
    from bt_nodes import HandSlot
    from robot_sim.robot import Robot
    from tasks.cleanup.skills import skill_library

    robot = Robot(cleanup_world(load_scene(SCENE)))
    lift = skill_library(robot, [])["lift"]
    right, left = HandSlot("a"), HandSlot("b")
    right.side, left.side = "right", "left"
    behaviours = [lift("lift soy_milk", "soy_milk", right), lift("lift rusk", "rusk", left), lift("lift cereal_bars", "cereal_bars", left)]
    t = robot.time
    for b in behaviours:
        b.tick_once()
    assert robot.time == t
    assert behaviours[0].status.value == "RUNNING" and behaviours[0].feedback_message == "lift soy_milk: approach"
    assert behaviours[1].status.value == "FAILURE" and behaviours[1].feedback_message == "blocked: soy_milk on top"
    assert behaviours[2].status.value == "RUNNING" and behaviours[2].feedback_message == "lift cereal_bars: looking"


def test_an_object_the_task_does_not_handle_may_stay_on_the_table(default_demos, tmp_path):
    doc = json.loads(SCENE.read_text())
    doc["objects"].append({"name": "mug", "size": [0.06, 0.06, 0.09], "mass": 0.2, "pose": [0.62, 0.35]})
    (tmp_path / "scene.json").write_text(json.dumps(doc))
    result = run_mission(load_scene(tmp_path / "scene.json"), default_demos)
    assert result.success, result.message
    assert sorted(result.objects_in_box) == ["cereal_bars", "rusk", "soy_milk"]
