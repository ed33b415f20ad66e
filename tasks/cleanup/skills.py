"""py_trees behaviours around robot_sim's skill state machines, and the skill library for ``build_tree``.

They live here, not in ``bt_nodes``, because ``bt_nodes`` must not know ``robot_sim``. Each behaviour owns
one :class:`robot_sim.skills.Skill`: ``initialise`` creates it for the arm its thread acquired, ``update``
steps it (decides and sets the arm's targets, never blocking), ``terminate(INVALID)`` cancels it, and
``feedback_message`` says what it does or, on FAILURE, why (``"not visible"``, ``"blocked: soy_milk on
top"``, ...), which the selector records as the reason. The caller owns the clock: after every tree tick it
advances the robot by one control tick (:meth:`robot_sim.robot.Robot.tick`), so that skills running at once
(one per arm) share one control tick instead of each advancing the simulation.

With a :class:`tasks.cleanup.workspace.Workspaces` (two arms moving at once: a concurrent mission, or the
threads of a bimanual subtask), a behaviour asks it for the postures its skill will pass through before it
creates the skill, and waits (RUNNING, ``waiting for the left arm``) until they keep clear of the other arm.

The library's verbs: ``lift`` (grasp from above and raise), ``hold`` (the same grasp, held where it was
raised until the thread's next action: the holding hand of a bimanual subtask) and ``drop`` (into the box:
:class:`tasks.cleanup.drop.Drop`).

Arms are chosen at run time (:class:`ArmChooser`, given to each thread's :class:`bt_nodes.HandSlot` as its
``rank``): when a thread starts, each arm is asked whether its IK reaches the grasp (approach, grasp, lift)
and, for a thread that drops the object, the carry and the release over the box; the able arms are taken
an arm whose lift goes there directly before one that has to go by way of its ready posture first, then
the one whose drop goes lower into the box (the bottom before what was dropped before), then one
whose wrist takes the least turn to its place there, then the cheapest (joint travel, joint-limit margin),
an arm that failed ``unreachable`` on the object after one that has not. An arm that failed ``unreachable`` on an object :data:`UNREACHABLE_TRIES` times is not
asked again for it until something has been dropped (the world changed); when no arm is left the thread
fails at once with ``unreachable by either arm``. When no arm both lifts the object and drops it, or each
one that does has failed at it before, the thread hands it over (:mod:`tasks.cleanup.handover`) where a
relay exists: the arm that lifts it puts it down where the other lifts it and drops it.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import typing

import py_trees
from py_trees.common import Status

from bt_nodes import ArmChoice, HandSlot, TreeBuildError
from bt_nodes.hands import hand_table, switch_hand
from robot_sim import grasp as grasping
from robot_sim import reasons
from robot_sim import skills as sim_skills
from robot_sim.arm import other_arm
from robot_sim.robot import Robot
from tasks.cleanup.doable import pick_and_drop
from tasks.cleanup.drop import Drop, Footprint
from tasks.cleanup.handover import HandOver, Relay, plan_relay
from tasks.cleanup.workspace import Workspaces
from ttm.action import Action

#: Simulated seconds after which a skill waiting for its claim plans its postures again (the world moved).
REPLAN = 0.5
#: ... and asks again for its claim this often (s).
RECHECK = 0.1
#: Simulated seconds a claim waits for the other arm idling in its way, with no yield posture that clears it,
#: before the skill fails ``unreachable`` (a drop puts its object back first).
STUCK_TIME = 1.0
#: An arm is not asked again for an object after it failed ``unreachable`` on it this many times (until
#: something is dropped): one failure of a move the IK check passed need not repeat (a stall, the other
#: arm in the way), and a mission of two objects lost the object at once.
UNREACHABLE_TRIES = 2
#: Of two arms, the one whose drop lets the object go lower into the box (by at least a centimetre: the
#: decimals kept) comes first: on the bottom, not on what was dropped before, where an arm reaching less far
#: across the box finds its place.
DROP_LEVEL = 2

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
        chooser: told how each skill ended (arm choice remembers unreachable arms).
        workspaces: when both arms may move at once, the claims that keep them apart.
        drops: whether the thread drops ``obj`` after this (a lift's claim then covers that drop too).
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
        workspaces: Workspaces | None = None,
        drops: typing.Callable[[], bool] = lambda: False,
    ):
        super().__init__(name=action)
        self.robot, self.make, self.obj, self.hand, self.events = robot, make, obj, hand, events
        self.chooser, self.workspaces, self.drops = chooser, workspaces, drops
        self.skill: sim_skills.Skill | None = None
        self._plan: tuple | None = None
        self._table = None  # the hand table, for a hand-over

    def initialise(self) -> None:
        self.skill, self._plan, self._unplanned, self._next_check, self._waiting = None, None, False, -math.inf, None
        self._stuck_since: float | None = None
        self._claimed = self.side  # the arm whose claim this is (a hand-over goes on with the other arm)
        self.feedback_message = f"{self.name}: starting"
        if self.workspaces is None or self.side is None:
            self.skill = self._make()

    def _make(self) -> sim_skills.Skill:
        """The skill; a drop keeps off the place in the box that the other arm's pending drop reserved, and
        hands the object over when arm choice planned a relay for it."""
        taken = self.workspaces.taken(self.side) if self.workspaces is not None and self.side is not None else []
        relay = self._relay(self.side)
        if self.make is Drop and relay is not None:
            return HandOver(self.robot, relay, taken, take=self._take)
        if self.make is Drop and self.side is not None:
            return Drop(self.robot, self.obj, self.side, taken=taken)
        return self.make(self.robot, self.obj, self.side)

    def _relay(self, side: str | None) -> Relay | None:
        """The hand-over arm choice planned for this thread's object, given by ``side`` (None without one)."""
        relay = self.chooser.relays.get(self.obj) if self.chooser is not None else None
        return relay if relay is not None and relay.giver == side else None

    def _take(self) -> bool:
        """Let the thread go on with the other arm (the hand table's say), once the object lies at the relay;
        the giving arm's claim ends there (another thread waiting for the space it claimed would otherwise
        wait for this one, which waits for that thread's arm)."""
        if self._table is None:
            self._table = hand_table(self)
        if self.workspaces is not None and self._claimed is not None:
            self.workspaces.ended(self._claimed)
        return switch_hand(self._table, self.hand, self.skill.relay.taker)

    @property
    def side(self) -> str | None:
        return self.hand.side if self.hand else None

    def update(self) -> Status:
        if self.skill is None:  # waiting for a workspace claim
            why = self._claim()
            if why and not self._given_up():
                self.feedback_message = f"{self.name}: {why}"
                return Status.RUNNING
            if why and self.make is not Drop:  # the other arm idles in the way of this one, and nothing frees it
                return self._unreachable()
            self.skill = self._make()
            if why:  # a drop that cannot start: the object goes back where it was lifted from
                self.skill.abandon(reasons.UNREACHABLE)
        status = self.skill.step()
        if self._unplanned and status is sim_skills.Status.RUNNING and self.skill.phase != self.skill.first_phase:
            # it found its object only now (it was hidden): claim the lift it just planned, or give way
            self._unplanned = False
            if self._claim(fresh=True):
                self.skill.cancel()
                self.feedback_message = reasons.arm_in_the_way(self._other)
                return Status.FAILURE
        if status is sim_skills.Status.RUNNING:
            self.feedback_message = f"{self.name}: {self.skill.doing}"
        elif status is sim_skills.Status.FAILURE:
            self.feedback_message = self.skill.reason
        else:
            self.feedback_message = "done"
        return _STATUS[status]

    @property
    def _other(self) -> str:
        return other_arm(self.side)

    def _given_up(self) -> bool:
        """Whether the claim has waited :data:`STUCK_TIME` for the other arm idling in its way with no yield
        posture that clears it (:meth:`Workspaces.stuck`): waiting longer would wait for ever one subtask at
        a time, and two waiting lifts would wait for each other."""
        if not self.workspaces.stuck(self.side):
            self._stuck_since = None
            return False
        if self._stuck_since is None:
            self._stuck_since = self.robot.time
        return self.robot.time - self._stuck_since >= STUCK_TIME

    def _unreachable(self) -> Status:
        """Fail ``unreachable`` before the arm moves, as the skill itself would (arm choice hears of it)."""
        if self.chooser is not None:
            self.chooser.unreachable(self.obj, self.side)
        self.events.append(SkillEvent(self.name, self.obj, self.side, "failure", reasons.UNREACHABLE, self.robot.time))
        self.feedback_message = reasons.UNREACHABLE
        return Status.FAILURE

    def _claim(self, fresh: bool = False) -> str | None:
        """Ask the workspaces for this skill's postures (planned again every :data:`REPLAN` s while it waits):
        None when granted."""
        ws, side, now = self.workspaces, self.side, self.robot.time
        if not fresh and now < self._next_check:
            return self._waiting
        if fresh or self._plan is None or now - self._plan[-1] >= REPLAN:
            self._plan = (*self._route(ws, side), now)
        postures, pending, held, spot, _ = self._plan
        carry = self.make is Drop
        if not carry and postures and spot is None and self.drops() and ws.taken(side):
            # its drop finds no place but the one the other arm's drop reserved: wait until that one is done
            self._waiting = f"waiting for the {self._other} arm's drop"
        else:
            self._waiting = ws.request(side, postures, pending, held, carry=carry, spot=spot)
        self._next_check = now + RECHECK
        return self._waiting

    def _route(self, ws: Workspaces, side: str) -> tuple[list, list, str | None, Footprint | None]:
        """(postures of the skill, of the drop that follows, the object moving with the hand, the place in the
        box that drop aims at)."""
        robot = self.robot
        relay = self._relay(side)
        relay = relay.target if relay is not None else None
        if self.make is Drop:
            grip = robot.held.get(side)
            if grip is None or grip.object != self.obj:
                return [], [], None, None  # it fails ``not held`` without moving
            pos, rot = robot.arms[side].commanded_pose()
            route = ws.drop_route(side, robot.arms[side].q.copy(), pos, grip, math.atan2(-rot[0, 1], rot[1, 1]), relay)
            # no drop place reached: the skill puts the object back where its lift took it from
            return (route[0] if route is not None else ws.arms[side].route[::-1]), [], self.obj, None
        planned = ws.lift_route(side, self.obj)
        if planned is None:  # hidden, blocked, outside the envelope or unreachable: it fails before moving
            self._unplanned = True
            return [], [], None, None
        postures, lifted, grip, yaw = planned
        drop = ws.drop_route(side, postures[-1], lifted, grip, yaw, relay) if self.drops() else None
        pending, spot = drop if drop is not None else ([], None)
        return postures, pending, None, spot

    def terminate(self, new_status: Status) -> None:
        if self.workspaces is not None and self._claimed is not None and self._plan is not None:
            self.workspaces.ended(self._claimed)
        if self.skill is None:
            return
        if new_status == Status.INVALID:
            self.skill.cancel()
        if self.chooser is not None:
            self.chooser.ended(self.obj, self.skill)
        if isinstance(self.skill, HandOver):  # what each arm did: the put-down, the lift and the drop
            for phase, part, ended in self.skill.done[:-1]:
                self.events.append(SkillEvent(f"{phase} {self.obj}", self.obj, part.hand, part.status.value, part.reason, ended))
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
        self.failed: collections.Counter[tuple[str, str]] = collections.Counter()  # (object, arm) -> failures ``unreachable``
        self.relays: dict[str, Relay] = {}  # object -> the hand-over planned for the thread that lifts it

    def ranking(self, obj: str, drops: bool) -> typing.Callable[[typing.Sequence[str]], ArmChoice]:
        """The ``rank`` of a thread that lifts ``obj`` (and drops it into the box when ``drops``)."""
        return lambda arms: self.rank(obj, drops, arms)

    def rank(self, obj: str, drops: bool, arms: typing.Sequence[str]) -> ArmChoice:
        robot = self.robot
        candidates = [a for a in arms if self.failed[obj, a] < UNREACHABLE_TRIES]
        if not candidates:
            return ArmChoice((), reasons.UNREACHABLE_BY_EITHER_ARM)
        obs = robot.look(obj)
        if not obs.visible or robot.on_top_of(obj) or grasping.envelope(obs.size, robot.mass_of(obj), obs.shape):
            return ArmChoice(tuple(candidates))  # the lift itself says why it cannot start
        costs = []
        for side in candidates:
            able = pick_and_drop(robot, side, obs, drops)
            if able is not None:  # an arm that failed on it goes after one that has not, one that goes by way of
                # its ready posture after one that goes there directly; one that drops it lower, then one whose
                # wrist takes the least turn there (the other arm, reaching across, may), first
                costs.append((self.failed[obj, side], able.detour, round(able.release_height, DROP_LEVEL), able.turned, able.cost, side))
        self.relays.pop(obj, None)
        if drops and (not costs or min(c[0] for c in costs) > 0):
            # no arm clears it away alone, or each that can has failed at it: a hand-over, one arm lifting it
            # and the other dropping it (also by an arm whose whole clearing failed ``unreachable``: its lift
            # alone may not fail, where the other arm idling in the way of the drop made it fail, say)
            for side in sorted(arms, key=lambda a: self.failed[obj, a]):
                relay = plan_relay(robot, obs, side)
                if relay is not None:
                    self.relays[obj] = relay
                    return ArmChoice((side,))
        if not costs:
            return ArmChoice((), reasons.UNREACHABLE_BY_EITHER_ARM)
        return ArmChoice(tuple(side for *_, side in sorted(costs)))

    def unreachable(self, obj: str, side: str) -> None:
        """Count a failure ``unreachable`` of arm ``side`` on ``obj``."""
        self.failed[obj, side] += 1

    def ended(self, obj: str, skill: sim_skills.Skill) -> None:
        """Count an arm that could not reach ``obj``; forget all of that once something was dropped."""
        if skill.reason == reasons.UNREACHABLE and skill.hand is not None:
            self.unreachable(obj, skill.hand)
        elif isinstance(skill, (Drop, HandOver)) and skill.status is sim_skills.Status.SUCCESS:
            self.failed.clear()


def skill_library(robot: Robot, events: list[SkillEvent], workspaces: Workspaces | None = None) -> dict[str, typing.Callable[..., py_trees.behaviour.Behaviour]]:
    """Factories for :func:`bt_nodes.build_tree`: verb -> ``(action, obj, hand) -> Behaviour``.

    ``lift`` and ``hold`` give their thread's slot the arm ranking of an :class:`ArmChooser`; with
    ``workspaces`` every skill claims the space it sweeps before its arm moves.
    """
    chooser = ArmChooser(robot)
    drops: dict[int, set[str]] = {}

    def slot_drops(slot, obj) -> bool:
        return obj in drops.get(id(slot), ())

    def factory(make, ranks: bool):
        def build(action: str, obj: str | None, hand) -> py_trees.behaviour.Behaviour:
            if not obj:  # found when the tree is built, not when the robot looks for nothing
                raise TreeBuildError(f"{action!r}: the robot's {Action.parse(action).verb} needs an object (\"lift soy_milk\")")
            if ranks and hand is not None:
                # the thread's later actions are built after this one: ask at run time whether it drops
                hand.rank = lambda arms, slot=hand, o=obj: chooser.rank(o, slot_drops(slot, o), arms)
            if make is Drop and hand is not None:
                drops.setdefault(id(hand), set()).add(obj)
            return SkillBehaviour(action, robot, make, obj, hand, events, chooser, workspaces,
                                  drops=lambda slot=hand, o=obj: slot is not None and slot_drops(slot, o))

        return build

    return {"lift": factory(sim_skills.Lift, True), "hold": factory(sim_skills.Lift, True), "drop": factory(Drop, False)}
