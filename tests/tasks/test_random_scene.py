"""The random scene generator: reproducible, within the grasp envelope, stacks and occlusions, admissible
demonstrations, as simulated (the world is built and settles; the head camera decides what is hidden)."""

import json
import math

import numpy as np
import pytest

from robot_sim import grasp
from robot_sim.perception import HeadCamera
from robot_sim.scene import scene_from_dict, scene_to_dict
from tasks.cleanup import RandomScene, random_scene
from tasks.cleanup.arena import cleanup_world
from tasks.cli import main

SEEDS = range(40)


@pytest.fixture(scope="module")
def scenes() -> list[RandomScene]:
    return [random_scene(s) for s in SEEDS]


def test_the_same_seed_gives_the_same_scene_and_demonstrations():
    a, b = random_scene(7), random_scene(7)
    assert scene_to_dict(a.scene) == scene_to_dict(b.scene) and a.demonstrations == b.demonstrations
    assert a.summary() == b.summary() and json.loads(json.dumps(a.summary())) == a.summary()
    assert scene_to_dict(random_scene(8).scene) != scene_to_dict(a.scene)


def test_counts_shapes_stacks_and_occlusions_vary_over_seeds(scenes):
    counts = [len(rs.scene.objects) for rs in scenes]
    assert min(counts) >= 2 and max(counts) <= 10 and len(set(counts)) >= 6
    shapes = {o.shape for rs in scenes for o in rs.scene.objects}
    assert shapes == {"box", "cylinder"}
    assert sum(bool(rs.stacks) for rs in scenes) >= 10
    assert sum(bool(rs.occluded) for rs in scenes) >= 3
    assert [len(random_scene(3, objects=n).scene.objects) for n in (1, 6, 10)] == [1, 6, 10]
    for bad in (0, 11, True):
        with pytest.raises(ValueError, match="--objects"):
            random_scene(3, objects=bad)


def test_objects_lie_in_the_grasp_envelope_at_any_yaw(scenes):
    objects = [o for rs in scenes for o in rs.scene.objects]
    for o in objects:
        assert grasp.envelope(np.array(o.size), o.mass) == "", o
        assert 0.01 <= o.size[2] <= 0.25 and 0.05 <= o.mass <= 3.0
    yaws = [o.pose[2] for o in objects if o.pose is not None]
    assert min(yaws) < -90 and max(yaws) > 90


def test_scenes_settle_in_simulation_and_the_camera_agrees_with_the_summary(scenes):
    for rs in scenes[:12]:
        world = cleanup_world(rs.scene, settle=0.5)
        placed = rs.scene.placements()
        for name, p in placed.items():  # nothing falls over or slides off its support
            assert np.linalg.norm(world.position(name) - p.position) < 0.01, (rs.seed, name)
        camera = HeadCamera(world.model)
        hidden = {n for n in rs.scene.names if not camera.observe(world.data, n).visible}
        assert hidden == set(rs.occluded), rs.seed
        for stack in rs.stacks:
            for below, above in zip(stack, stack[1:]):
                assert rs.scene.object(above).on == below


def test_demonstrations_show_admissible_orders_of_every_object(scenes):
    orders = set()
    for rs in scenes:
        for demo in rs.demonstrations:
            lifts = [seg.object for _, seg in demo.segments if seg.verb == "lift"]
            assert sorted(lifts) == sorted(rs.scene.names)
            for o in rs.scene.objects:
                if o.on is not None:  # what lies on top is cleared first
                    assert lifts.index(o.name) < lifts.index(o.on)
            orders.add((rs.seed, tuple(lifts)))
    assert len({o for s, o in orders if s == 9}) >= 2  # the demonstrations of one scene differ


def test_scene_documents_round_trip(scenes):
    for rs in scenes[:10]:
        again = scene_from_dict(json.loads(json.dumps(rs.to_dict())), "again")
        assert scene_to_dict(again) == scene_to_dict(rs.scene)


def test_the_command_line_reruns_a_random_scene(capsys):
    code = main(["mission", "cleanup", "--random-scene", "2", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert out["random_scene"] == random_scene(2).summary()
    assert code == (0 if out["success"] else 1)
    assert set(out["completed"]) <= set(out["random_scene"]["names"])


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--objects", "3"], "--objects needs --random-scene"),
        (["--random-scene", "1", "--objects", "11"], "--objects must be an integer from 1 to 10"),
        (["--random-scene", "1", "--scene", "x.json"], "either --scene or --random-scene"),
    ],
)
def test_bad_random_scene_arguments_exit_2(capsys, argv, message):
    assert main(["mission", "cleanup", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_cylinders_are_seen_with_their_size_and_no_yaw(scenes):
    rs = next(rs for rs in scenes if any(o.shape == "cylinder" and o.name not in rs.occluded for o in rs.scene.objects))
    world = cleanup_world(rs.scene)
    o = next(o for o in rs.scene.objects if o.shape == "cylinder" and o.name not in rs.occluded)
    obs = HeadCamera(world.model).observe(world.data, o.name)
    assert obs.visible and obs.shape == "cylinder" and obs.yaw == 0.0
    assert np.allclose(obs.size, o.size) and not math.isnan(obs.visible_fraction)


def test_the_box_is_sized_for_the_objects_on_the_table(scenes):
    from tasks.cleanup.generator import BOX_GAP, BOX_ROOM

    for rs in scenes:
        need = BOX_ROOM * sum((o.size[0] + BOX_GAP) * (o.size[1] + BOX_GAP) for o in rs.scene.objects)
        inner = rs.scene.box.inner_size
        assert inner[0] * inner[1] >= need - 1e-9, rs.seed
        assert max(inner) >= max(max(o.size[:2]) for o in rs.scene.objects) + 2 * BOX_GAP, rs.seed


def test_arm_choice_finds_an_arm_for_every_object_it_sees_at_the_start(scenes):
    # the generator accepts a scene only when tasks.cleanup.doable.pick_and_drop finds, for every object, an
    # arm that lifts it and drops it into the box: the same answer arm choice gives the mission
    from robot_sim.robot import Robot
    from tasks.cleanup.skills import ArmChooser

    for rs in scenes[:15]:
        robot = Robot(cleanup_world(rs.scene))
        chooser = ArmChooser(robot)
        for o in rs.scene.objects:
            if o.name in rs.occluded or robot.on_top_of(o.name):
                continue
            choice = chooser.rank(o.name, True, ("right", "left"))
            assert choice.arms, (rs.seed, o.name, choice)


def test_a_layout_no_arm_can_clear_is_drawn_again(monkeypatch):
    import tasks.cleanup.doable as doable

    before = scene_to_dict(random_scene(5, objects=3).scene)
    real, asked = doable.pick_and_drop, []

    def refuse_the_first(robot, side, obs, *args, **kwargs):  # as if no arm reached the first layout's objects
        if robot.world not in asked:  # (kept alive: ids are not reused)
            asked.append(robot.world)
        return None if len(asked) == 1 else real(robot, side, obs, *args, **kwargs)

    monkeypatch.setattr(doable, "pick_and_drop", refuse_the_first)
    rs = random_scene(5, objects=3)
    assert len(asked) >= 2 and len(rs.scene.objects) == 3
    assert scene_to_dict(rs.scene) != before


def test_an_object_seen_outside_the_envelope_is_one_no_arm_clears_not_an_error():
    # seed 203024620 (8 objects): a layout where the yogurt settled leaning on a neighbour, seen as the 26 x
    # 17 cm box round it (too wide for the gripper): asked whether an arm can clear it away, the generator's
    # check planned its grasp and raised AssertionError. Now no arm can (the layout is drawn again).
    from robot_sim.perception import Observation
    from robot_sim.robot import Robot
    from tasks.cleanup.doable import pick_and_drop

    rs = random_scene(203024620, objects=8)
    assert len(rs.scene.objects) == 8
    robot = Robot(cleanup_world(rs.scene))
    seen = robot.look(rs.scene.objects[0].name)
    assert seen.visible
    wide = Observation(seen.name, 1.0, True, seen.position, seen.yaw, np.array([0.26, 0.17, 0.23]), "box", seen.rotation, 0.6)
    assert grasp.envelope(wide.size, robot.mass_of(wide.name), wide.shape) == "too wide"
    assert all(pick_and_drop(robot, side, wide) is None for side in ("left", "right"))
    assert any(pick_and_drop(robot, side, seen) is not None for side in ("left", "right"))


def test_a_neighbour_that_keeps_the_hand_off_an_object_is_demonstrated_first():
    # seed 1077 (7 objects): the 8.6 cm pepper stands 15 cm beside the 2.1 cm pasta, under the 27 cm palm of
    # the pasta's only grasp; the demonstrations showed the pasta first, and the mission deadlocked on
    # `blocked: pepper beside` with the pepper waiting for the pasta. Now they show the pepper first.
    from robot_sim import skills
    from robot_sim.robot import Robot

    rs = random_scene(1077, objects=7)
    robot = Robot(cleanup_world(rs.scene))
    pasta = robot.look("pasta")
    assert skills.held_off_by(robot, pasta, skills.plan_lift(robot, pasta)) == "blocked: pepper beside"
    for demo in rs.demonstrations:
        lifts = [seg.object for _, seg in demo.segments if seg.verb == "lift"]
        assert lifts.index("pepper") < lifts.index("pasta"), lifts
