"""py_trees execution layer for temporal task models (depends on :mod:`ttm` and py_trees only).

Embed :class:`AdmissibleSubtaskSelector` in any tree, or build the whole task with :func:`build_tree`.

Modules: :mod:`bt_nodes.selector` (the selector), with :mod:`bt_nodes.records` (its records of a run and
their blackboard keys), :mod:`bt_nodes.constraints` (the live model it reads, compiled once per change),
:mod:`bt_nodes.agenda` (which children may start) and :mod:`bt_nodes.feedback` (its messages); :mod:`bt_nodes.subtask`
(subtask subtrees: :class:`Thread`, :func:`subtask_tree`; :func:`build_tree`, the skill interface),
:mod:`bt_nodes.hands` (run-time arm allocation), :mod:`bt_nodes.shared` (actions several subtasks
share), :mod:`bt_nodes.synchronise` (fixed relations between threads at run time), :mod:`bt_nodes.gate`
(the decorator both hold skills with), :mod:`bt_nodes.display`
(text and DOT views) and :mod:`bt_nodes.ticklog` (the JSON-lines tick log).
"""

from bt_nodes.hands import DEFAULT_ARMS, HANDS_NAMESPACE, AcquireHand, ArmChoice, HandSlot
from bt_nodes.selector import (
    BLACKBOARD_NAMESPACE,
    WAIT_REASONS,
    AdmissibleSubtasks,
    AdmissibleSubtaskSelector,
    Attempt,
    default_namespace,
)
from bt_nodes.shared import Occurrence, RunOnce
from bt_nodes.subtask import MissingSkillError, Thread, TreeBuildError, build_tree, check_skills, subtask_tree
from bt_nodes.synchronise import RelationGate, SubtaskParallel, Synchroniser
from bt_nodes.ticklog import TickLogVisitor, read_tick_log, snapshot

__all__ = [
    "AcquireHand",
    "AdmissibleSubtaskSelector",
    "AdmissibleSubtasks",
    "ArmChoice",
    "Attempt",
    "BLACKBOARD_NAMESPACE",
    "DEFAULT_ARMS",
    "HANDS_NAMESPACE",
    "HandSlot",
    "MissingSkillError",
    "Occurrence",
    "RelationGate",
    "RunOnce",
    "SubtaskParallel",
    "Synchroniser",
    "Thread",
    "TickLogVisitor",
    "TreeBuildError",
    "WAIT_REASONS",
    "build_tree",
    "check_skills",
    "default_namespace",
    "read_tick_log",
    "snapshot",
    "subtask_tree",
]
