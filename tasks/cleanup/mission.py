"""The clean-up mission: learn the task model from demonstrations, infer, build the tree, run it on the robot.

The paper's Section V-C: with the human demonstration weighted 9, only "soy milk before rusk" is left; the
robot tries the cereal bars first (the demonstrated order starts there), cannot see them behind the soy
milk, clears the soy milk instead, then takes the cereal bars and the rusk. With only the 9 synthetic
demonstrations the plan is cereal bars -> soy milk -> rusk and the mission ends in a deadlock.
"""

from __future__ import annotations

import dataclasses
import random
import time
import typing

import py_trees
from py_trees.common import Status

from bt_nodes import AdmissibleSubtaskSelector, build_tree
from bt_nodes import Attempt as SelectorAttempt
from bt_nodes.ticklog import TickLogVisitor
from robot_sim.robot import Robot
from robot_sim.scene import Scene
from tasks.cleanup.arena import cleanup_world
from tasks.cleanup.doable import doable
from tasks.cleanup.skills import SkillEvent, skill_library
from tasks.cleanup.workspace import Workspaces
from ttm.demonstration import Demonstration
from ttm.inference import infer
from ttm.model import TemporalTaskModel
from ttm.structure import TaskStructure

#: Simulated seconds after which an unfinished mission fails.
MAX_SIM_TIME = 120.0
#: Simulated seconds the world runs on after the tree ends, so that dropped objects come to rest.
SETTLE_TIME = 0.5
#: Jitter (m) of the object poses for ``seed``.
JITTER = 0.01


@dataclasses.dataclass(frozen=True)
class Attempt:
    """One attempt at a subtask: which, on what object, with which arm, how it ended and when (simulated s).

    ``status`` is ``success`` or ``failure`` (the subtask was not achieved); the selector's own word for
    it (``deferred`` for a wait, ``interrupted``) is in :attr:`MissionResult.history`.
    """

    subtask: str
    object: str
    hand: str | None
    status: str
    reason: str
    sim_time: float


@dataclasses.dataclass(frozen=True)
class MissionResult:
    """What happened.

    Attributes:
        success: the tree succeeded and every object the task drops lies in the box (objects of the scene
            that the task does not handle may stay on the table).
        message: the selector's last word (``"all 3 subtasks done: ..."`` or ``"deadlock: ..."``).
        attempts: subtask attempts in the order they ended (``sim_time`` from the start of the mission), from
            the selector's typed history.
        completed: the objects of the subtasks done, in order.
        objects_in_box: objects inside the box at the end, judged by their simulated positions.
        constraint_violations: the model's constraints the order of ``completed`` broke (``"soy_milk before rusk"``
            when the rusk was done first, or without the soy milk).
        sim_time_s, wall_time_s: simulated and wall-clock duration of the run (learning included).
        loop_wall_s: wall-clock time of the control loop alone (ticks, skills, IK, perception, physics).
        ticks: behaviour-tree ticks.
        structure: the inferred task structure the tree was built from.
        events: every skill that ended (lift/drop), in order.
        history: the selector's typed attempt records (:class:`bt_nodes.Attempt`; times in simulated s),
            which ``attempts`` is built from: status ``success``, ``failure`` (an attempt spent),
            ``deferred`` (waiting for the world: ``not visible``, ``blocked``) or ``interrupted``.
    """

    success: bool
    message: str
    attempts: tuple[Attempt, ...]
    completed: tuple[str, ...]
    objects_in_box: tuple[str, ...]
    constraint_violations: tuple[str, ...]
    sim_time_s: float
    wall_time_s: float
    loop_wall_s: float
    ticks: int
    structure: TaskStructure
    events: tuple[SkillEvent, ...]
    history: tuple[SelectorAttempt, ...] = ()

    def to_dict(self) -> dict[str, typing.Any]:
        """The ``--json`` document."""
        return {
            "success": self.success,
            "message": self.message,
            "attempts": [dataclasses.asdict(a) for a in self.attempts],
            "completed": list(self.completed),
            "objects_in_box": list(self.objects_in_box),
            "constraint_violations": list(self.constraint_violations),
            "sim_time_s": round(self.sim_time_s, 3),
            "wall_time_s": round(self.wall_time_s, 3),
            "history": [dataclasses.asdict(a) for a in self.history],
        }


def learn(demonstrations: typing.Iterable[Demonstration]) -> TaskStructure:
    """The task structure inferred from the demonstrations, each weighted by its own weight."""
    model = TemporalTaskModel()
    model.update(list(demonstrations))
    return infer(model)


def jitter(scene: Scene, seed: int | None, amount: float = JITTER) -> Scene:
    """The scene with object poses moved by up to ``amount`` in x and y, or unchanged for ``seed`` None."""
    return scene if seed is None else scene.jittered(random.Random(seed), amount)


def dropped(structure: TaskStructure) -> set[str]:
    """The objects the task puts into the box: those of its ``drop`` actions."""
    return {a.object for s in structure.subtasks for a in s.typed_actions if a.verb == "drop" and a.object}


def attempts(selector: AdmissibleSubtaskSelector, structure: TaskStructure, events: typing.Sequence[SkillEvent], start: float) -> list[Attempt]:
    """The mission's attempt records from the selector's history (its clock is the simulated time).

    The arm of an attempt is the arm of the last skill of that subtask that ended during it.
    """
    actions = {s.name: frozenset(s.actions) for s in structure.subtasks}
    objects = {s.name: s.object or s.name for s in structure.subtasks}
    out = []
    for a in selector.history:
        during = [e for e in events if e.action in actions[a.child] and a.start_time <= e.sim_time <= a.end_time]
        out.append(Attempt(a.child, objects[a.child], during[-1].hand if during else None,
                           "success" if a.status == "success" else "failure", a.reason,
                           round(a.end_time - start, 3)))
    return out


def violations(structure: TaskStructure, done: typing.Sequence[str]) -> list[str]:
    """Every constraint ``a before b`` of the model (transitively) that the order ``done`` (subtask names) broke."""
    closure = structure.precedence_graph(closure=True, names=True)
    position = {n: i for i, n in enumerate(done)}
    return [
        f"{a} before {b}"
        for a, b in closure.edges
        if b in position and (a not in position or position[a] > position[b])
    ]


def _signature(root: py_trees.behaviour.Behaviour) -> tuple:
    return tuple((b.name, b.status) for b in root.iterate())


def run_mission(
    scene: Scene,
    demonstrations: typing.Sequence[Demonstration],
    *,
    robot: Robot | None = None,
    tree_log: str | typing.TextIO | None = None,
    on_tick: typing.Callable[[Robot], None] | None = None,
    on_tree_change: typing.Callable[[py_trees.behaviour.Behaviour], None] | None = None,
    on_record: typing.Callable[[dict[str, typing.Any]], None] | None = None,
    on_plan: typing.Callable[[TaskStructure], None] | None = None,
    max_sim_time: float = MAX_SIM_TIME,
    skip_missing: bool = False,
    concurrent: bool = False,
) -> MissionResult:
    """Learn, infer, build the behaviour tree and tick it until it ends or ``max_sim_time`` passes.

    Args:
        scene: the scene (already jittered if wanted).
        demonstrations: the demonstrations to learn from (weights as given in them).
        robot: a robot already built on a world of ``scene`` (default: a new one).
        tree_log: a path (or text stream) for the JSON-lines tick log; its records carry ``sim_time``,
            simulated seconds since the start of the mission.
        on_record: called with every tick log record as the tree runs (a report, captions).
        on_plan: called with the inferred structure before the robot starts.
        on_tick: called after every tick (recording, a viewer, a test's ground-truth monitor).
        on_tree_change: called with the root whenever some node's status changed.
        max_sim_time: simulated seconds before the mission is given up.
        skip_missing: leave out the subtasks of objects the scene lacks instead of failing.
        concurrent: run two independent subtasks at once, one per arm (the selector's ``max_concurrent=2``).
            Either way every skill first claims the space its arm sweeps (:mod:`tasks.cleanup.workspace`),
            so that the arms never meet: one subtask at a time too, the idle arm is where it parked (or
            stopped) and may hang in the other arm's way; it is sent aside before that arm comes.

    Raises:
        bt_nodes.MissingSkillError: when the demonstrations contain actions other than lift and drop.
        tasks.cleanup.doable.MissingObjects: when they handle objects the scene lacks (and not ``skip_missing``).
        tasks.cleanup.doable.NothingToDo: when they give nothing to do in this scene.
    """
    wall = time.perf_counter()
    learned = learn(demonstrations)
    robot = robot or Robot(cleanup_world(scene))
    events: list[SkillEvent] = []
    workspaces = Workspaces(robot)  # one subtask at a time too: the idle arm may be in the way
    library = skill_library(robot, events, workspaces)
    root = build_tree(learned, library, name="clean up")  # first: a missing skill is the more precise error
    structure = doable(learned, scene.names, skip_missing)
    boxed = dropped(structure) & set(robot.world.scene.names)
    postconditions = {  # a subtask whose object lies in the box is done, whoever put it there
        s.name: (lambda o=s.object: robot.world.in_box(o)) for s in structure.subtasks if s.object in boxed
    }
    root = build_tree(structure, library, name="clean up", done_when=postconditions, clock=lambda: robot.time,
                      max_concurrent=2 if concurrent else 1)
    if on_plan:
        on_plan(structure)
    tree = py_trees.trees.BehaviourTree(root)
    start, signature, ticks = robot.time, None, 0
    log = TickLogVisitor(tree_log, clock=lambda: robot.time - start, on_record=on_record) if tree_log or on_record else None
    if log:
        tree.add_visitor(log)
    loop = time.perf_counter()
    try:
        while True:
            tree.tick()  # the skills decide and set targets ...
            ticks += 1
            if root.status == Status.RUNNING:
                robot.tick()  # ... and the robot moves for one control tick
            if on_tick:
                on_tick(robot)
            if on_tree_change and (now := _signature(root)) != signature:
                signature = now
                on_tree_change(root)
            if root.status in (Status.SUCCESS, Status.FAILURE):
                message = root.feedback_message
                break
            if robot.time - start > max_sim_time:
                message = f"timeout: the mission did not end within {max_sim_time:g} simulated s"
                root.stop(Status.INVALID)
                break
        for _ in range(round(SETTLE_TIME / robot.tick_period)):
            robot.tick()
            if on_tick:
                on_tick(robot)
    finally:
        if log:
            log.close()
    loop = time.perf_counter() - loop
    subtasks = {s.name: s for s in structure.subtasks}
    done = [n for n in root.done if n in subtasks]
    in_box = robot.world.objects_in_box()
    return MissionResult(
        success=root.status == Status.SUCCESS and dropped(structure) <= set(in_box),
        message=message,
        attempts=tuple(attempts(root, structure, events, start)),
        completed=tuple(done),
        objects_in_box=tuple(in_box),
        constraint_violations=tuple(violations(structure, done)),
        sim_time_s=robot.time - start,
        wall_time_s=time.perf_counter() - wall,
        loop_wall_s=loop,
        ticks=ticks,
        structure=structure,
        events=tuple(events),
        history=tuple(dataclasses.replace(a, start_time=round(a.start_time - start, 3), end_time=round(a.end_time - start, 3))
                      for a in root.history),
    )
