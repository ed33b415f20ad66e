"""What of an inferred task a scene can do: a mission with nothing to do, or with objects the scene lacks,
is bad input (exit 2), not a success with every object still on the table; and which arm can clear an
object away (:func:`pick_and_drop`), the one answer that arm choice and the scene generator both use."""

from __future__ import annotations

import dataclasses
import typing

import networkx as nx
import numpy as np

from robot_sim import grasp as grasping
from robot_sim import skills as sim_skills
from robot_sim.perception import Observation
from robot_sim.reach import Reach
from robot_sim.robot import Robot
from tasks.cleanup.drop import box_floor, plan_drop
from ttm.errors import InputError
from ttm.structure import TaskStructure


class NothingToDo(InputError):
    """The demonstrations give the robot nothing to do in this scene."""


class MissingObjects(InputError):
    """The demonstrations handle objects that the scene does not have."""

    def __init__(self, objects: typing.Sequence[str]):
        self.objects = tuple(objects)
        super().__init__(f"the demonstrations handle objects the scene does not have: {', '.join(objects)} "
                         "(--skip-missing leaves their subtasks out)")


def objects_of(structure: TaskStructure, subtask_id: str) -> set[str]:
    """The objects the actions of one subtask handle."""
    return {a.object for a in structure.subtask(subtask_id).typed_actions if a.object}


def doable(structure: TaskStructure, scene_objects: typing.Collection[str], skip_missing: bool = False) -> TaskStructure:
    """``structure`` checked against the objects of the scene.

    Args:
        structure: the inferred task.
        scene_objects: the names of the scene's objects.
        skip_missing: leave out the subtasks that handle an object the scene lacks (their order to the
            others is kept through them: a before b before c stays a before c without b), instead of failing.

    Raises:
        MissingObjects: when subtasks handle objects the scene lacks (and not ``skip_missing``).
        NothingToDo: when no subtask is left that handles an object of the scene.
    """
    have = set(scene_objects)
    missing = {s.id: objects_of(structure, s.id) - have for s in structure.subtasks}
    absent = sorted(set().union(*missing.values()))
    if absent and not skip_missing:
        raise MissingObjects(absent)
    keep = [s for s in structure.subtasks if not missing[s.id] and objects_of(structure, s.id)]
    if not keep:
        raise NothingToDo("the demonstrations give nothing to do in this scene"
                          f" ({len(structure.subtasks)} subtasks inferred, none handles an object of the scene)")
    if len(keep) == len(structure.subtasks):
        return structure
    ids = {s.id for s in keep}
    closure = structure.precedence_graph(closure=True).subgraph(ids)
    return TaskStructure(
        subtasks=tuple(keep),
        precedence=tuple(sorted(nx.transitive_reduction(closure).edges)),
        left_out=structure.left_out,
        removed_precedences=structure.removed_precedences,
    )


@dataclasses.dataclass(frozen=True)
class Clearing(Reach):
    """The reach of a lift and the drop after it (the cost adds up both), how high (m) above the box's
    bottom the drop lets the object go (0 for a lift alone): onto what was dropped before, higher; whether
    the wrist takes the quarter turn to its place in the box instead of the least one; and whether the lift
    goes by way of the ready posture (:class:`robot_sim.skills.LiftPath`)."""

    release_height: float = 0.0
    turned: bool = False
    detour: bool = False


def pick_and_drop(robot: Robot, side: str, obs: Observation, drops: bool = True, q0: np.ndarray | None = None) -> Clearing | None:
    """Whether ``side`` can lift the object seen as ``obs`` (the approach over what lies on its way, the grasp
    and the lift, as :class:`robot_sim.skills.Lift` plans them, with the hand clear of the box:
    :func:`robot_sim.skills.fixture_in_the_way`) and, when it ``drops``, carry it on to the first
    place in the box it reaches (:func:`tasks.cleanup.drop.plan_drop`), starting from posture ``q0`` (default:
    its commanded posture); the reach of the whole, None when it cannot."""
    if grasping.envelope(obs.size, robot.mass_of(obs.name), obs.shape):
        return None  # too heavy, too wide or too thin as it is seen (a box leaning on another is wider)
    plan = sim_skills.plan_lift(robot, obs)
    if sim_skills.fixture_in_the_way(robot, obs, plan):
        return None  # the palm or the pads would land on the box: no arm grasps it there
    lift = sim_skills.lift_path(robot, side, plan, obs, q0)
    if lift is None:
        return None
    pick = lift.reach
    if not drops:
        return Clearing(side, True, pick.cost, pick.q, detour=lift.detour)
    grip = sim_skills.held_grasp(obs, plan)
    planned = plan_drop(robot, side, pick.q, plan.lifted, grip, plan.yaw)
    if planned is None:
        return None
    target, _, carry = planned
    return Clearing(side, True, pick.cost + carry.cost, carry.q, float(target.release[2] - grip.depth - box_floor(robot)), target.turned,
                    lift.detour)
