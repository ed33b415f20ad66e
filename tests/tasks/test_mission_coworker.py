"""A human co-worker in the clean-up mission: a subtask's postcondition ("the object is in the box") holds
because a person did it, and the robot goes on with whatever is admissible (issue 9, postconditions)."""

import mujoco
import numpy as np

from robot_sim.scene import load_scene
from tasks.cleanup import DEMONSTRATIONS, SCENE
from tasks.cleanup.mission import run_mission
from ttm.demonstration import load_demonstrations


def put_into_box(world, name: str, dx: float) -> None:
    """What the co-worker does: the object appears in the box, ``dx`` from its centre, and rests there."""
    joint = world.model.body_jntadr[world.body(name)]
    q, v = world.model.jnt_qposadr[joint], world.model.jnt_dofadr[joint]
    box, table = world.scene.box, world.scene.table
    world.data.qpos[q:q + 7] = [box.centre[0] + dx, box.centre[1], table.height + 0.04, 1.0, 0.0, 0.0, 0.0]
    world.data.qvel[v:v + 6] = 0.0
    mujoco.mj_forward(world.model, world.data)


def test_a_co_worker_clears_the_rusk_mid_mission_and_the_robot_never_touches_it():
    state = {"moved_at": None, "rusk_after": []}

    def co_worker(robot) -> None:
        world = robot.world
        if state["moved_at"] is None and world.in_box("soy_milk"):  # the milk is off the rusk: a person takes the rusk
            put_into_box(world, "rusk", dx=0.11)
            state["moved_at"] = robot.time
        elif state["moved_at"] is not None:
            state["rusk_after"].append(world.position("rusk").copy())

    result = run_mission(load_scene(SCENE), load_demonstrations(DEMONSTRATIONS), on_tick=co_worker)

    assert state["moved_at"] is not None and result.success, result.message
    assert sorted(result.objects_in_box) == ["cereal_bars", "rusk", "soy_milk"]
    assert not [e for e in result.events if e.object == "rusk"]  # no skill ever ran on the rusk
    assert "rusk" not in {a.subtask for a in result.attempts} and "rusk" not in {a.child for a in result.history}
    assert set(result.completed) == {"soy_milk", "cereal_bars", "rusk"}
    resting = np.array(state["rusk_after"][len(state["rusk_after"]) // 2:])
    assert np.ptp(resting, axis=0).max() < 0.01  # it lay still in the box: nothing picked it up again
