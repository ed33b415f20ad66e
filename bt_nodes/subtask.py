"""Subtask subtrees from a TaskStructure and skills, and the whole task tree: :func:`build_tree`.

``skills`` maps an action verb to a factory ``factory(action, obj, hand) -> Behaviour``:

* ``action``: the full action name, ``"lift soy_milk"`` (name the behaviour by it, so trees and
  messages read well);
* ``obj``: the object, ``"soy_milk"`` (None for an action without one);
* ``hand``: a :class:`~bt_nodes.hands.HandSlot`, empty at build time; read ``hand.side`` when the
  behaviour starts (``initialise``) to know which arm to move, or set ``hand.prefer`` at build time when
  the skill needs a particular arm.

Skill behaviours follow the py_trees lifecycle: ``initialise`` starts the work, ``update`` never blocks,
``terminate(INVALID)`` cancels it, and ``feedback_message`` says what happens and, on FAILURE, why (the
selector records it as the reason, e.g. ``"not visible"``).

A unimanual subtask becomes a :class:`Thread` (a memory Sequence: acquire an arm, then
the thread's actions); a subtask with more threads a :class:`~bt_nodes.synchronise.SubtaskParallel` of
threads, each action bound by a fixed relation to another thread wrapped in a
:class:`~bt_nodes.synchronise.RelationGate`. Every subtask subtree is named by the subtask's name, so
the selector's records and messages read ``cereal_bars``, ``soy_milk``, ... Every behaviour of the tree
has its own name (``acquire hand (soy_milk)``), and a subtask subtree that fails carries its failing
skill's ``feedback_message`` (the selector's reason) on itself. An action that several subtasks share
runs as :mod:`bt_nodes.shared` says: a hold in each, any other once.
"""

from __future__ import annotations

import typing

import networkx as nx
import py_trees
from py_trees.common import Status

from bt_nodes.hands import DEFAULT_ARMS, AcquireHand, HandSlot, hand_table, release_hand
from bt_nodes.selector import AdmissibleSubtaskSelector, ConstraintSource, Order
from bt_nodes.shared import Occurrence, RunOnce, occurrences
from bt_nodes.synchronise import Condition, RelationGate, SubtaskParallel, Synchroniser, conditions
from ttm.action import Action
from ttm.errors import InputError
from ttm.structure import Subtask, TaskStructure

SkillFactory = typing.Callable[[str, typing.Optional[str], HandSlot], py_trees.behaviour.Behaviour]
Skills = typing.Mapping[str, SkillFactory]


class TreeBuildError(InputError):
    """A task structure this robot's tree cannot be built for (a missing skill, too few arms)."""


class MissingSkillError(TreeBuildError, LookupError):
    """The skill library has no factory for some actions of a task; the message names each of them."""

    def __init__(self, missing: typing.Sequence[tuple[str, str]], known: typing.Iterable[str]):
        self.missing = tuple(missing)
        listed = ", ".join(f"{action!r} (subtask {where})" for action, where in self.missing)
        have = ", ".join(sorted(known)) or "none"
        super().__init__(f"no skill for {listed}; skills exist for: {have}")

    def __str__(self) -> str:
        return str(self.args[0])


class Thread(py_trees.composites.Sequence):
    """One thread of a subtask: acquire an arm, run the actions in order, give the arm back.

    Args:
        name: the behaviour name.
        slot: the hand slot its skills were built with.
        actions: the skill behaviours, in order.

    Its arm-taking child is named ``acquire hand (<slot label>)``, so every behaviour of a tree has its
    own name (and py_trees' blackboard views tell the writers of the hand table apart). On FAILURE its
    feedback message is the failing child's.
    """

    def __init__(self, name: str, slot: HandSlot, actions: typing.Sequence[py_trees.behaviour.Behaviour]):
        super().__init__(name=name, memory=True, children=[AcquireHand(slot, name=f"acquire hand ({slot.label})"), *actions])
        self.slot = slot
        self._table = hand_table(self)

    def terminate(self, new_status: Status) -> None:
        """Pass a failure's reason up; release the arm on any outcome (done, failed or halted)."""
        if new_status == Status.FAILURE and self.current_child is not None:
            self.feedback_message = self.current_child.feedback_message
        release_hand(self._table, self.slot)


def check_skills(structure: TaskStructure, skills: Skills) -> None:
    """Raise :class:`MissingSkillError` naming every action of ``structure`` whose verb has no skill."""
    missing = [
        (action, s.name)
        for s in structure.subtasks
        for thread in s.threads
        for action in thread
        if Action.parse(action).verb not in skills
    ]
    if missing:
        raise MissingSkillError(missing, skills)


def _skill(action: str, skills: Skills, hand: HandSlot) -> py_trees.behaviour.Behaviour:
    typed = Action.parse(action)
    behaviour = skills[typed.verb](action, typed.object, hand)
    if not isinstance(behaviour, py_trees.behaviour.Behaviour):
        raise TypeError(f"the skill for {typed.verb!r} returned {type(behaviour).__name__} for {action!r}, not a py_trees Behaviour")
    return behaviour


def subtask_tree(subtask: Subtask, skills: Skills, arms: typing.Sequence[str] = DEFAULT_ARMS,
                 shared: typing.Mapping[str, Occurrence] | None = None) -> py_trees.behaviour.Behaviour:
    """The subtree of one subtask, named by the subtask's name.

    Args:
        subtask: its threads and fixed relations.
        skills: verb -> factory (see the module documentation).
        arms: the robot's arms, in order of preference.
        shared: the occurrences of actions that this subtask shares with others and must not run again
            (:func:`bt_nodes.shared.occurrences`); each such action runs in a :class:`~bt_nodes.shared.RunOnce`.

    Raises:
        MissingSkillError: for an action without a skill.
        TreeBuildError: for a subtask with more threads than the robot has arms (it could never start).
    """
    check_skills(TaskStructure(subtasks=(subtask,)), skills)
    if len(subtask.threads) > len(arms):
        raise TreeBuildError(
            f"subtask {subtask.name}: its {len(subtask.threads)} threads need as many arms, "
            f"the robot has {len(arms)} ({', '.join(arms) or 'none'})"
        )
    shared = shared or {}

    def skill(action: str, slot: HandSlot) -> py_trees.behaviour.Behaviour:
        behaviour = _skill(action, skills, slot)
        return RunOnce(subtask.name, behaviour, shared[action]) if action in shared else behaviour

    if len(subtask.threads) == 1:
        slot = HandSlot(subtask.name, arms)
        return Thread(subtask.name, slot, [skill(a, slot) for a in subtask.threads[0]])
    thread_of = {a: i for i, thread in enumerate(subtask.threads) for a in thread}
    rules: dict[str, list[Condition]] = {}
    for relation in subtask.relations:
        ts, tt = thread_of.get(relation.source), thread_of.get(relation.target)
        if ts is None or tt is None or ts == tt:
            continue  # within one thread the thread's order already holds
        rules.setdefault(relation.source, [])  # both ends need a gate: it stamps their events
        rules.setdefault(relation.target, [])
        for c in conditions(relation):
            rules[c.action].append(c)
    sync = Synchroniser()
    threads = []
    for i, thread in enumerate(subtask.threads):
        slot = HandSlot(f"{subtask.name} thread {i + 1}", arms)
        actions = []
        for a in thread:
            behaviour = skill(a, slot)
            actions.append(RelationGate(a, behaviour, sync, rules[a]) if a in rules else behaviour)
        threads.append(Thread(slot.label, slot, actions))
    return SubtaskParallel(subtask.name, threads, sync)


def build_tree(
    structure: TaskStructure,
    skills: Skills,
    name: str = "task",
    constraints: ConstraintSource | None = None,
    order: Order | None = None,
    retries: int = 3,
    arms: typing.Sequence[str] = DEFAULT_ARMS,
    max_concurrent: int = 1,
    **options: typing.Any,
) -> AdmissibleSubtaskSelector:
    """The task as a tree: an :class:`AdmissibleSubtaskSelector` over one subtree per subtask.

    Every action is checked for a skill before anything is built, so a missing skill is an error now,
    not in the middle of a run. No action occurrence runs twice (:mod:`bt_nodes.shared`): a hold shared
    by several subtasks is held in each, any other shared action runs once, in the subtask that reaches
    it first, while the others wait for it.

    Args:
        structure: the inferred subtasks and their precedence.
        skills: verb -> factory ``(action, obj, hand) -> Behaviour``.
        name: the selector's name (and blackboard namespace, ``/admissible/<name>``).
        constraints: what the selector reads at each choice (default: ``structure``); pass
            ``lambda: infer(model)`` to follow a model updated while the tree runs.
        order: the selector's preference (default: the most often demonstrated order).
        retries: attempts per subtask.
        arms: the robot's arms, in order of preference.
        max_concurrent: subtasks that may run at once (2: two unimanual subtasks, one per arm).
        options: passed on to :class:`AdmissibleSubtaskSelector` (``done_when``, ``resume``,
            ``wait_reasons``, ``max_deferrals``, ``retry_delay``, ``clock``).

    The children come in an admissible order (the most often demonstrated one where the precedence
    allows it), so views list them as they may run; each declares the arms it needs (one per thread)
    in the selector's ``arms_needed``.

    Raises:
        MissingSkillError: naming every action without a skill.
        ValueError: for a subtask with more threads than ``arms``.
    """
    check_skills(structure, skills)
    subtasks = {s.id: s for s in structure.subtasks}
    rank = {s.id: i for i, s in enumerate(structure.subtasks)}
    graph = nx.DiGraph(structure.precedence)
    graph.add_nodes_from(subtasks)
    ids = nx.lexicographical_topological_sort(graph, key=rank.get) if nx.is_directed_acyclic_graph(graph) else subtasks
    shared = occurrences(structure)
    children = [subtask_tree(subtasks[i], skills, arms, shared) for i in ids]
    return AdmissibleSubtaskSelector(
        name, structure if constraints is None else constraints, children, order=order, retries=retries,
        max_concurrent=max_concurrent, arms=len(arms), arms_needed={s.name: len(s.threads) for s in structure.subtasks},
        **options,
    )
