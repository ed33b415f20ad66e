"""The result of inference: subtasks with their intra-subtask relations, and the order between subtasks."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import networkx as nx

from ttm.allen import Relation, parse_relation
from ttm.errors import InputError

STRUCTURE_FORMAT = "ttm-structure/1"


@dataclass(frozen=True)
class FixedRelation:
    """One relation fixed between two actions of a subtask: ``source relation target``."""

    source: str
    relation: Relation
    target: str

    def basic(self) -> "FixedRelation":
        """The same relation stated with a basic relation: ``b after a`` becomes ``a before b``."""
        return self if self.relation.is_basic else FixedRelation(self.target, self.relation.inverse, self.source)

    def to_dict(self) -> dict[str, str]:
        return {"from": self.source, "relation": self.relation.value, "to": self.target}


def subtask_kind(n_threads: int) -> str:
    """``unimanual`` for one thread, ``bimanual`` for two, ``multimanual`` for more (:attr:`Subtask.kind`)."""
    return {1: "unimanual", 2: "bimanual"}.get(n_threads, "multimanual")


@dataclass(frozen=True)
class Subtask:
    """A set of temporally tightly coupled actions (paper, Section IV-D, step 4).

    Attributes:
        id: ``S1``, ``S2``, ... numbered in the most often demonstrated order.
        name: a readable label, the object most of its actions handle (``"soy_milk"``).
        actions: its actions, sorted.
        threads: the execution threads, each a chain of actions linked by ``meets`` on one object.
        kind: ``unimanual`` (1 thread), ``bimanual`` (2) or ``multimanual`` (more, not split further).
        relations: the fixed intra-subtask relations, always stated with a basic relation.
    """

    id: str
    name: str
    actions: tuple[str, ...]
    threads: tuple[tuple[str, ...], ...]
    kind: str
    relations: tuple[FixedRelation, ...] = ()

    def relation(self, a: str, b: str) -> Relation | None:
        """The fixed relation of action ``a`` to action ``b``, or None."""
        for r in self.relations:
            if (r.source, r.target) == (a, b):
                return r.relation
            if (r.source, r.target) == (b, a):
                return r.relation.inverse
        return None

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "name": self.name,
            "actions": list(self.actions),
            "kind": self.kind,
            "threads": [list(t) for t in self.threads],
            "relations": [r.to_dict() for r in self.relations],
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Subtask":
        return cls(
            id=d["id"],
            name=d.get("name", d["id"]),
            actions=tuple(d["actions"]),
            threads=tuple(tuple(t) for t in d["threads"]),
            kind=d["kind"],
            relations=tuple(
                FixedRelation(r["from"], parse_relation(r["relation"]), r["to"]) for r in d.get("relations", ())
            ),
        )


@dataclass(frozen=True)
class TaskStructure:
    """Subtasks and the precedence between them (the ``ttm-structure/1`` document).

    Attributes:
        subtasks: in the most often demonstrated order (which respects the precedence).
        precedence: ``(a, b)`` subtask-id pairs meaning a before b, as the transitive reduction.
        left_out: actions inference did not use, with the reason (too little support, ...).
        removed_precedences: action pairs whose contradictory precedence step 1 removed.
    """

    subtasks: tuple[Subtask, ...]
    precedence: tuple[tuple[str, str], ...] = ()
    left_out: tuple[tuple[str, str], ...] = ()
    removed_precedences: tuple[tuple[str, str], ...] = field(default=(), compare=False)

    def subtask(self, key: str) -> Subtask:
        """The subtask whose id or name is ``key``.

        Raises:
            KeyError: when there is none.
        """
        for s in self.subtasks:
            if key in (s.id, s.name):
                return s
        raise KeyError(f"no subtask {key!r} (have {', '.join(s.id + '/' + s.name for s in self.subtasks)})")

    def subtask_of(self, action: str) -> list[Subtask]:
        """The subtasks that contain ``action`` (more than one for a split shared action)."""
        return [s for s in self.subtasks if action in s.actions]

    @property
    def order(self) -> tuple[str, ...]:
        """Subtask ids in the most often demonstrated order."""
        return tuple(s.id for s in self.subtasks)

    def precedence_graph(self, closure: bool = False, names: bool = False) -> nx.DiGraph:
        """The precedence DAG over subtasks; an edge a -> b means a before b.

        Args:
            closure: the transitive closure instead of the reduction.
            names: label nodes with subtask names instead of ids.
        """
        label = {s.id: (s.name if names else s.id) for s in self.subtasks}
        g = nx.DiGraph()
        g.add_nodes_from(label[s.id] for s in self.subtasks)
        g.add_edges_from((label[a], label[b]) for a, b in self.precedence)
        return nx.transitive_closure_dag(g) if closure else g

    def to_dict(self, closure: bool = False) -> dict[str, Any]:
        edges = self.precedence_graph(closure=closure).edges if closure else self.precedence
        order = {s.id: i for i, s in enumerate(self.subtasks)}
        return {
            "format": STRUCTURE_FORMAT,
            "subtasks": [s.to_dict() for s in self.subtasks],
            "subtask_relations": [
                {"from": a, "relation": Relation.BEFORE.value, "to": b}
                for a, b in sorted(edges, key=lambda e: (order[e[0]], order[e[1]]))
            ],
            "left_out": [{"action": a, "reason": why} for a, why in self.left_out],
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "TaskStructure":
        """Read a ``ttm-structure/1`` document (a closure is reduced again).

        Raises:
            InputError: for another format tag, a malformed subtask, a relation to an unknown subtask or
                a cyclic order.
        """
        if not isinstance(d, dict) or d.get("format") != STRUCTURE_FORMAT:
            got = d.get("format") if isinstance(d, dict) else type(d).__name__
            raise InputError(f"not a {STRUCTURE_FORMAT} document (format: {got!r})")
        try:
            subtasks = tuple(Subtask.from_dict(s) for s in d["subtasks"])
            edges = [(r["from"], r["to"]) for r in d.get("subtask_relations", ())]
        except KeyError as e:
            raise InputError(f"malformed {STRUCTURE_FORMAT} document: missing key {e}") from None
        except (TypeError, ValueError, AttributeError) as e:
            raise InputError(f"malformed {STRUCTURE_FORMAT} document: {e}") from None
        ids = {s.id for s in subtasks}
        unknown = sorted({x for e in edges for x in e} - ids)
        if unknown:
            raise InputError(f"subtask_relations name unknown subtasks: {', '.join(map(str, unknown))}")
        g = nx.DiGraph(edges)
        g.add_nodes_from(ids)
        if not nx.is_directed_acyclic_graph(g):
            raise InputError(f"subtask_relations form a cycle: {' -> '.join(a for a, _ in nx.find_cycle(g))}")
        return cls(
            subtasks=subtasks,
            precedence=tuple(sorted(nx.transitive_reduction(g).edges)),
            left_out=tuple((x["action"], x["reason"]) for x in d.get("left_out", ())),
        )
