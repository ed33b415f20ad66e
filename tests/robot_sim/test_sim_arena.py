"""The world is built dm_control style: the robot's model, the table arena (MJCF data) attached to it, a
task's fixtures, then the free objects; robot_sim itself builds no box."""

import mujoco
import numpy as np
import pytest

from robot_sim import arena
from robot_sim.arm import PARK, SIDES, key_id
from robot_sim.scene import scene_from_dict
from robot_sim.world import World, build_spec

TABLE = {"centre": [0.6, 0.1], "size": [0.9, 1.4], "height": 0.7}
BRICK = {"name": "brick", "size": [0.1, 0.06, 0.05], "mass": 0.4, "pose": [0.5, 0.2, 30]}


def _scene(**extra):
    return scene_from_dict({"table": TABLE, "objects": [BRICK], **extra}, "arena test")


def test_the_table_is_placed_and_sized_from_the_scene_and_objects_rest_on_it():
    world = World(_scene())
    m, d = world.model, world.data
    top = m.geom("table_top").id
    half = m.geom_size[top]
    assert np.allclose(d.geom_xpos[top], [0.6, 0.1, 0.7 - half[2]]) and np.allclose(half[:2], [0.45, 0.7])
    for k in range(1, 5):  # a leg under each corner
        leg = m.geom(f"table_leg_{k}").id
        x, y, z = d.geom_xpos[leg]
        assert abs(abs(x - 0.6) - (0.45 - arena.LEG_INSET)) < 1e-9 and abs(abs(y - 0.1) - (0.7 - arena.LEG_INSET)) < 1e-9
        assert z + m.geom_size[leg][2] < 0.7 and z - m.geom_size[leg][2] < 0.03  # from near the floor up into the top
    world.step(500)
    assert world.position("brick")[2] == pytest.approx(0.7 + 0.025, abs=0.001)  # settled on the top, not in it


def test_robot_sim_builds_no_box_but_a_task_adds_its_own_fixtures():
    assert mujoco.mj_name2id(World(_scene()).model, mujoco.mjtObj.mjOBJ_BODY, "box") < 0

    def shelf(spec, scene):  # a user's fixture: a block at the back of their table
        body = spec.worldbody.add_body(name="shelf", pos=[0.9, 0.1, scene.table.height])
        arena.add_static_box(body, "shelf_block", [0, 0, 0.1], [0.05, 0.3, 0.1], (0.5, 0.5, 0.5, 1))

    m = World(_scene(), fixtures=[shelf]).model
    g, brick = m.geom("shelf_block").id, m.geom("brick").id
    assert m.body_jntnum[m.geom_bodyid[g]] == 0  # static
    assert m.geom_contype[g] & m.geom_conaffinity[brick] and m.geom_contype[brick] & m.geom_conaffinity[g]
    assert [m.body(b).name for b in range(m.nbody)][-2:] == ["shelf", "brick"]  # fixtures before the objects


def test_the_arena_keeps_its_names_and_attaching_it_writes_no_log(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    m = build_spec(_scene()).compile()
    assert [m.light(i).name for i in range(m.nlight)] == ["key", "fill"]
    assert {"floor", "table_top"} <= {m.geom(i).name for i in range(m.ngeom)}
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, "overview") >= 0
    assert list(tmp_path.iterdir()) == []  # no MUJOCO_LOG.TXT: MuJoCo had nothing to warn about


def test_every_contact_in_the_world_is_alike_robot_arena_and_objects():
    m = World(_scene()).model
    assert np.all(m.geom_solref == m.geom_solref[0]) and np.all(m.geom_solimp == m.geom_solimp[0])
    assert np.allclose(m.geom_solref[0], [0.002, 1])


def test_the_robot_keeps_its_ready_and_park_keyframes_and_starts_parked():
    world = World(_scene())
    m = world.model
    assert [m.key(i).name for i in range(m.nkey)] == ["ready", "park"]
    park = m.key_qpos[key_id(m, PARK)]
    for side in SIDES:
        arm = world.arms[side]
        assert np.allclose(world.data.ctrl[arm.actuators], park[arm.qpos])
