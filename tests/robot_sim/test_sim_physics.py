"""The physics of the robot model as compiled: actuator ranges, keyframes, contacts."""

import mujoco
import numpy as np

from robot_sim.arm import PARK, READY, key_id
from robot_sim.robot import Robot
from robot_sim.scene import load_scene, scene_from_dict
from robot_sim.world import PenetrationMonitor, World
from tasks.cleanup.arena import cleanup_world


def test_every_actuator_has_a_ctrlrange_within_its_joints_range(robot):
    m = robot.model
    assert m.nu == 18
    for a in range(m.nu):
        name = m.actuator(a).name
        assert m.actuator_ctrllimited[a], f"{name} has no ctrlrange"
        low, high = m.actuator_ctrlrange[a]
        joint = m.actuator_trnid[a, 0]
        assert low < high, name
        assert m.jnt_range[joint, 0] - 1e-9 <= low and high <= m.jnt_range[joint, 1] + 1e-9, name


def test_a_servo_target_beyond_the_joint_limit_is_clamped_to_the_limit(robot):
    arm = robot.world.arms["right"]
    robot.data.ctrl[arm.actuators[0]] = 10.0  # far beyond r_j1's range (-1, 2)
    for _ in range(100):
        robot.tick()
    assert robot.data.qpos[arm.qpos[0]] <= arm.upper[0] + 0.02


def test_the_arms_start_in_the_park_keyframe_and_the_ik_rests_in_the_ready_keyframe(robot):
    m = robot.model
    park, ready = m.key_qpos[key_id(m, PARK)], m.key_qpos[key_id(m, READY)]
    for side, arm in robot.world.arms.items():
        np.testing.assert_allclose(arm.park, park[arm.qpos])
        np.testing.assert_allclose(arm.rest, ready[arm.qpos])
        # simulated, after the world settled: the arm holds its park posture, the fingers half open
        np.testing.assert_allclose(robot.data.qpos[arm.qpos], arm.park, atol=0.01)
        np.testing.assert_allclose(robot.data.qpos[arm.finger_qpos], park[arm.finger_qpos], atol=0.002)
        # mirror images: j1, j4, j6 equal, the others opposite
        other = robot.world.arms["left" if side == "right" else "right"]
        np.testing.assert_allclose(arm.rest * [1, -1, -1, 1, -1, 1, -1], other.rest)


def test_the_ready_keyframe_points_the_grippers_down_where_the_model_says(robot):
    m = robot.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, key_id(m, READY))
    mujoco.mj_forward(m, d)
    for side, y in (("right", -0.32), ("left", 0.32)):
        site = robot.world.arms[side].site
        np.testing.assert_allclose(d.site_xpos[site], [0.45, y, 0.92], atol=0.02)
        assert d.site_xmat[site].reshape(3, 3)[:, 0] @ [0, 0, -1] > 0.99  # the grip axis points down


def test_no_penetration_deeper_than_3_mm_at_any_physics_step_of_the_default_mission():
    from tasks.cleanup import DEMONSTRATIONS, SCENE
    from tasks.cleanup.mission import run_mission
    from ttm.demonstration import load_demonstrations

    scene = load_scene(SCENE)
    monitor = PenetrationMonitor()
    world = cleanup_world(scene, on_step=[monitor])
    result = run_mission(scene, load_demonstrations(DEMONSTRATIONS), robot=Robot(world))
    assert result.success
    # every physics step was seen, the world's settling included, not one per control tick
    assert monitor.steps == round(world.time / world.model.opt.timestep)
    pairs = {p.geoms: p.depth for p in monitor.pairs()}
    # the contacts the limit is about did happen: each object between two finger pads and on the box bottom
    for name in scene.names:
        assert any(name in g and any(pad in g for pad in ("r_pad_l", "l_pad_l")) for g in pairs), name
        assert any(set(g) == {name, "box_bottom"} for g in pairs), name
    worst = monitor.worst()
    assert worst.depth <= 0.003, worst


def test_the_monitor_sees_an_overlap_that_the_physics_makes():
    # a heavy box dropped from 0.5 m onto the table: MuJoCo's soft contact lets it sink for a few steps
    scene = scene_from_dict({
        "table": {"centre": [0.55, 0.0], "size": [0.8, 1.3], "height": 0.75},
        "box": {"centre": [0.36, -0.42], "inner_size": [0.36, 0.22], "height": 0.12, "wall": 0.01},
        "objects": [{"name": "brick", "size": [0.1, 0.1, 0.05], "mass": 2.0, "pose": [0.6, 0.3, 0]}],
    }, "test scene")
    monitor = PenetrationMonitor()
    world = World(scene, settle=0.0, on_step=[monitor])
    brick = world.body("brick")
    world.data.qpos[world.model.jnt_qposadr[world.model.body_jntadr[brick]] + 2] += 0.5
    world.step(600)
    assert monitor.steps == 600
    worst = monitor.worst()
    assert set(worst.geoms) == {"brick", "table_top"}
    assert 0.0 < worst.depth < 0.003  # v = 3.1 m/s on impact
    assert abs(world.position("brick")[2] - 0.775) < 0.001  # at rest on the table, not in it


def test_the_collision_bits_are_as_documented(robot):
    m = robot.model

    def geoms(*bodies):
        return [g for g in range(m.ngeom) if m.body(m.geom_bodyid[g]).name in bodies]

    def collide(a, b):
        return bool(m.geom_contype[a] & m.geom_conaffinity[b] or m.geom_contype[b] & m.geom_conaffinity[a])

    links = {s: geoms(*(f"{s[0]}_{b}" for b in ("shoulder", "upper_arm", "forearm", "wrist"))) for s in ("right", "left")}
    hands = {s: geoms(*(f"{s[0]}_{b}" for b in ("hand", "finger_l", "finger_r"))) for s in ("right", "left")}
    fixtures = geoms("world", "table", "box")
    fixtures = [g for g in fixtures if m.geom_contype[g]]  # the table's legs are for show
    objects = geoms(*robot.world.scene.names)
    torso = geoms("torso", "head")
    assert all(len(v) == 4 for v in links.values()) and all(len(v) == 3 for v in hands.values())
    for side, other in (("right", "left"), ("left", "right")):
        own = links[side] + hands[side]
        assert not any(collide(a, b) for a in own for b in own)
        assert all(collide(a, b) for a in own for b in links[other] + hands[other])
        assert all(collide(a, b) for a in hands[side] for b in fixtures + objects)
        assert not any(collide(a, b) for a in links[side] for b in fixtures + objects)  # see robot_sim/arena.py
        assert not any(collide(a, b) for a in own for b in torso)
    assert all(collide(a, b) for a in objects for b in objects + fixtures)


def _crossing(robot):
    """Both hands sent across the middle at the same height, each to where the other is going through."""
    from robot_sim.control import top_down

    monitor = PenetrationMonitor()
    robot.world.on_step.append(monitor)
    for side, y in (("right", 0.12), ("left", -0.12)):
        robot.arms[side].move_to(np.array([0.42, y, 1.0]), top_down(0.0))
    touched = set()
    right, left = robot.world.arms["right"].bodies, robot.world.arms["left"].bodies
    for _ in range(round(3.0 / robot.tick_period)):
        robot.tick()
        for g1, g2 in robot.data.contact.geom[: robot.data.ncon]:
            b1, b2 = robot.model.geom_bodyid[g1], robot.model.geom_bodyid[g2]
            if (b1 in right and b2 in left) or (b1 in left and b2 in right):
                touched.add(tuple(sorted((robot.model.body(b1).name, robot.model.body(b2).name))))
    return touched, monitor


def test_arms_sent_through_each_other_collide_instead(robot):
    touched, monitor = _crossing(robot)
    assert touched  # the arms met
    arm_pairs = [p for p in monitor.pairs() if {p.geoms[0][:2], p.geoms[1][:2]} == {"r_", "l_"}]
    assert arm_pairs and all(p.depth < 0.01 for p in arm_pairs), arm_pairs[:3]
    # and they stopped short of where they were sent: the grip sites are still on their own sides
    site = {s: robot.data.site_xpos[robot.world.arms[s].site] for s in ("right", "left")}
    assert site["right"][1] < site["left"][1]
    assert robot.arms["right"].tracking_error() > 0.05 and robot.arms["left"].tracking_error() > 0.05
