"""The clean-up task builds its box itself (tasks.cleanup.arena) on robot_sim's table arena."""

import mujoco
import numpy as np
import pytest

from robot_sim.scene import load_scene, scene_from_dict
from robot_sim.world import World
from tasks.cleanup import SCENE
from tasks.cleanup.arena import cleanup_world

BOX = {"centre": [0.4, -0.35], "inner_size": [0.3, 0.2], "height": 0.1, "wall": 0.012}


def test_the_box_stands_on_the_table_where_and_as_large_as_the_scene_says():
    scene = scene_from_dict({"box": BOX, "objects": [{"name": "tea", "size": [0.06, 0.06, 0.1], "mass": 0.2, "pose": [0.5, 0.2]}]}, "box test")
    world = cleanup_world(scene)
    m, d = world.model, world.data

    def extent(name, axis):
        g = m.geom(name).id
        return d.geom_xpos[g][axis] - m.geom_size[g][axis], d.geom_xpos[g][axis] + m.geom_size[g][axis]

    table = scene.table.height
    assert extent("box_front", 0)[1] == pytest.approx(0.4 - 0.15) and extent("box_back", 0)[0] == pytest.approx(0.4 + 0.15)
    assert extent("box_right", 1)[1] == pytest.approx(-0.35 - 0.1) and extent("box_left", 1)[0] == pytest.approx(-0.35 + 0.1)
    assert extent("box_bottom", 2) == pytest.approx((table, table + 0.012))
    assert extent("box_front", 2)[1] == pytest.approx(table + 0.1)  # the rim
    assert m.body_jntnum[m.body("box").id] == 0


def test_the_clean_up_world_is_the_robot_sim_world_plus_the_box():
    scene = load_scene(SCENE)
    plain, cleanup = World(scene).model, cleanup_world(scene).model
    box = [cleanup.geom(i).name for i in range(cleanup.ngeom) if cleanup.body(cleanup.geom_bodyid[i]).name == "box"]
    assert box == ["box_bottom", "box_front", "box_back", "box_left", "box_right"]
    assert cleanup.ngeom == plain.ngeom + 5 and cleanup.nbody == plain.nbody + 1 and cleanup.nq == plain.nq
    assert np.array_equal(cleanup.geom_size[: plain.ngeom - len(scene.names)], plain.geom_size[: plain.ngeom - len(scene.names)])
    assert mujoco.mj_name2id(plain, mujoco.mjtObj.mjOBJ_BODY, "box") < 0
