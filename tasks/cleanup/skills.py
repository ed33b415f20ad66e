"""py_trees behaviours around robot_sim's skill state machines, and the skill library for ``build_tree``.

They live here, not in ``bt_nodes``, because ``bt_nodes`` must not know ``robot_sim``. Each behaviour owns
one :class:`robot_sim.skills.Skill`: ``initialise`` creates it for the arm its thread acquired, ``update``
steps it (decides and sets the arm's targets, never blocking), ``terminate(INVALID)`` cancels it, and
``feedback_message`` says what it does or, on FAILURE, why (``"not visible"``, ``"blocked: soy_milk on
top"``, ...), which the selector records as the reason. The caller owns the clock: after every tree tick it
advances the robot by one control tick (:meth:`robot_sim.robot.Robot.tick`), so that skills running at once
(one per arm) share one control tick instead of each advancing the simulation.

Arms are chosen at run time (:class:`ArmChooser`, given to each thread's :class:`bt_nodes.HandSlot` as its
``rank``): when a thread starts, each arm is asked whether its IK reaches the grasp (approach, grasp, lift)
and, for a thread that drops the object, the carry and the release over the box; the able arms are taken
cheapest first (joint travel, joint-limit margin). An arm that failed ``unreachable`` on an object is not
asked again for it until something has been dropped (the world changed); when no arm is left the thread
fails at once with ``unreachable by either arm``.
"""

from __future__ import annotations

import dataclasses
import typing

import py_trees
from py_trees.common import Status

from bt_nodes import ArmChoice, HandSlot, TreeBuildError
from robot_sim import grasp as grasping
from robot_sim import reasons
from robot_sim import skills as sim_skills
from robot_sim.reach import reach
from robot_sim.robot import Robot
from ttm.action import Action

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
        chooser: "ArmChooser | None" = None,
    ):
        super().__init__(name=action)
        self.robot, self.make, self.obj, self.hand, self.events = robot, make, obj, hand, events
        self.chooser = chooser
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
        if self.chooser is not None:
            self.chooser.ended(self.obj, self.skill)
        self.events.append(
            SkillEvent(self.name, self.obj, self.skill.hand, self.skill.status.value, self.skill.reason, self.robot.time)
        )
        self.skill = None


class ArmChooser:
    """Ranks the arms for a thread by IK reachability and cost (see the module documentation).

    Args:
        robot: the robot whose arms it ranks.
    """

    def __init__(self, robot: Robot):
        self.robot = robot
        self.failed: dict[str, set[str]] = {}  # object -> arms that failed ``unreachable`` on it

    def ranking(self, obj: str, drops: bool) -> typing.Callable[[typing.Sequence[str]], ArmChoice]:
        """The ``rank`` of a thread that lifts ``obj`` (and drops it into the box when ``drops``)."""
        return lambda arms: self.rank(obj, drops, arms)

    def rank(self, obj: str, drops: bool, arms: typing.Sequence[str]) -> ArmChoice:
        robot = self.robot
        candidates = [a for a in arms if a not in self.failed.get(obj, ())]
        if not candidates:
            return ArmChoice((), reasons.UNREACHABLE_BY_EITHER_ARM)
        obs = robot.look(obj)
        if not obs.visible or robot.on_top_of(obj) or grasping.envelope(obs.size, robot.mass_of(obj)):
            return ArmChoice(tuple(candidates))  # the lift itself says why it cannot start
        plan = sim_skills.plan_lift(robot, obs)
        costs = []
        for side in candidates:
            arm = robot.arms[side]
            start, _ = arm.commanded_pose()
            path = sim_skills.carry_path(robot, start, plan.pregrasp, grasping.PAD_TIP_BELOW_SITE, obj) + [plan.grasp, plan.lifted]
            pick = reach(robot.model, arm.scratch, arm.arm, [(p, plan.rot) for p in path], arm.q)
            if not pick.reachable:
                continue
            cost = pick.cost
            if drops:
                grip = sim_skills.Grasp(obj, plan.depth, plan.height, plan.grasp, tuple(obs.size), obs.shape, float(obs.yaw - plan.yaw), plan.width)
                planned = sim_skills.plan_drop(robot, side, pick.q, plan.lifted, grip, plan.yaw)
                if planned is None:
                    continue
                cost += planned[2].cost
            costs.append((cost, side))
        if not costs:
            return ArmChoice((), reasons.UNREACHABLE_BY_EITHER_ARM)
        return ArmChoice(tuple(side for _, side in sorted(costs)))

    def ended(self, obj: str, skill: sim_skills.Skill) -> None:
        """Remember an arm that could not reach ``obj``; forget all of that once something was dropped."""
        if skill.reason == reasons.UNREACHABLE and skill.hand is not None:
            self.failed.setdefault(obj, set()).add(skill.hand)
        elif isinstance(skill, sim_skills.Drop) and skill.status is sim_skills.Status.SUCCESS:
            self.failed.clear()


def skill_library(robot: Robot, events: list[SkillEvent]) -> dict[str, typing.Callable[..., py_trees.behaviour.Behaviour]]:
    """Factories for :func:`bt_nodes.build_tree`: verb -> ``(action, obj, hand) -> Behaviour``.

    The ``lift`` factory gives its thread's slot the arm ranking of an :class:`ArmChooser`.
    """
    chooser = ArmChooser(robot)

    def factory(make, ranks: bool):
        def build(action: str, obj: str | None, hand) -> py_trees.behaviour.Behaviour:
            if not obj:  # found when the tree is built, not when the robot looks for nothing
                raise TreeBuildError(f"{action!r}: the robot's {Action.parse(action).verb} needs an object (\"lift soy_milk\")")
            if ranks and hand is not None:
                # the thread's later actions are built after this one: ask at run time whether it drops
                hand.rank = lambda arms, slot=hand, o=obj: chooser.rank(o, slot_drops(slot, o), arms)
            return SkillBehaviour(action, robot, make, obj, hand, events, chooser)

        return build

    drops: dict[int, set[str]] = {}

    def slot_drops(slot, obj) -> bool:
        return obj in drops.get(id(slot), ())

    lift, drop = factory(sim_skills.Lift, True), factory(sim_skills.Drop, False)

    def build_drop(action: str, obj: str | None, hand) -> py_trees.behaviour.Behaviour:
        if hand is not None and obj:
            drops.setdefault(id(hand), set()).add(obj)
        return drop(action, obj, hand)

    return {"lift": lift, "drop": build_drop}
