"""py_trees behaviours around robot_sim's skill state machines, and the skill library for ``build_tree``.

They live here, not in ``bt_nodes``, because ``bt_nodes`` must not know ``robot_sim``. Each behaviour owns
one :class:`robot_sim.skills.Skill`: ``initialise`` creates it for the arm its thread acquired, ``update``
steps it (decides and sets the arm's targets, never blocking), ``terminate(INVALID)`` cancels it, and
``feedback_message`` says what it does or, on FAILURE, why (``"not visible"``, ``"blocked: soy_milk on
top"``, ...), which the selector records as the reason. The caller owns the clock: after every tree tick it
advances the robot by one control tick (:meth:`robot_sim.robot.Robot.tick`), so that skills running at once
(one per arm) share one control tick instead of each advancing the simulation.
"""

from __future__ import annotations

import dataclasses
import typing

import py_trees
from py_trees.common import Status

from bt_nodes import HandSlot, TreeBuildError
from robot_sim import skills as sim_skills
from robot_sim.robot import Robot
from ttm.demonstration import split_action

_STATUS = {
    sim_skills.Status.RUNNING: Status.RUNNING,
    sim_skills.Status.SUCCESS: Status.SUCCESS,
    sim_skills.Status.FAILURE: Status.FAILURE,
}


@dataclasses.dataclass(frozen=True)
class SkillEvent:
    """A skill behaviour that ended: which action, with which arm, how, why, and when (simulated s)."""

    action: str
    object: str | None
    hand: str | None
    status: str
    reason: str
    sim_time: float


class SkillBehaviour(py_trees.behaviour.Behaviour):
    """Runs one robot_sim skill as a py_trees leaf.

    Args:
        action: the action name (``"lift soy_milk"``), also the behaviour's name.
        robot: the simulated robot.
        make: builds the skill for an object and an arm (None: the skill chooses).
        obj: the object.
        hand: the slot of the thread this action belongs to.
        events: where finished skills are recorded.
    """

    def __init__(
        self,
        action: str,
        robot: Robot,
        make: typing.Callable[[Robot, str, str | None], sim_skills.Skill],
        obj: str,
        hand: HandSlot | None,
        events: list[SkillEvent],
    ):
        super().__init__(name=action)
        self.robot, self.make, self.obj, self.hand, self.events = robot, make, obj, hand, events
        self.skill: sim_skills.Skill | None = None

    def initialise(self) -> None:
        self.skill = self.make(self.robot, self.obj, self.hand.side if self.hand else None)
        self.feedback_message = f"{self.name}: starting"

    def update(self) -> Status:
        assert self.skill is not None
        status = self.skill.step()
        if status is sim_skills.Status.RUNNING:
            self.feedback_message = f"{self.name}: {self.skill.phase}"
        elif status is sim_skills.Status.FAILURE:
            self.feedback_message = self.skill.reason
        else:
            self.feedback_message = "done"
        return _STATUS[status]

    def terminate(self, new_status: Status) -> None:
        if self.skill is None:
            return
        if new_status == Status.INVALID:
            self.skill.cancel()
        self.events.append(
            SkillEvent(self.name, self.obj, self.skill.hand, self.skill.status.value, self.skill.reason, self.robot.time)
        )
        self.skill = None


def skill_library(robot: Robot, events: list[SkillEvent]) -> dict[str, typing.Callable[..., py_trees.behaviour.Behaviour]]:
    """Factories for :func:`bt_nodes.build_tree`: verb -> ``(action, obj, hand) -> Behaviour``."""

    def factory(make):
        def build(action: str, obj: str | None, hand) -> py_trees.behaviour.Behaviour:
            if not obj:  # found when the tree is built, not when the robot looks for nothing
                raise TreeBuildError(f"{action!r}: the robot's {split_action(action)[0]} needs an object (\"lift soy_milk\")")
            return SkillBehaviour(action, robot, make, obj, hand, events)

        return build

    return {"lift": factory(sim_skills.Lift), "drop": factory(sim_skills.Drop)}
