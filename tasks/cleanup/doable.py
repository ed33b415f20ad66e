"""What of an inferred task a scene can do: a mission with nothing to do, or with objects the scene lacks,
is bad input (exit 2), not a success with every object still on the table."""

from __future__ import annotations

import typing

import networkx as nx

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
