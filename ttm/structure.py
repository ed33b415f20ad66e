"""The result of inference: subtasks with their intra-subtask relations, and the order between subtasks."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import networkx as nx
import numpy as np

from ttm.action import Action, main_object
from ttm.allen import Relation, parse_relation
from ttm.errors import InputError
from ttm.files import Invalid, array, fields, name as checked_name, shown

STRUCTURE_FORMAT = "ttm-structure/1"
SPANNING = frozenset({Relation.CONTAINS, Relation.STARTED_BY, Relation.FINISHED_BY, Relation.EQUALS})
"""``a r b`` with r in this set: ``a`` spans ``b``, from b's start to its end or longer (a hold during a pour)."""


@dataclass(frozen=True)
class FixedRelation:
    """One relation fixed between two actions of a subtask: ``source relation target``."""

    source: str
    relation: Relation
    target: str

    @classmethod
    def stated_basic(cls, source: str, relation: Relation, target: str) -> "FixedRelation":
        """``source relation target`` stated with a basic relation, made once (inference makes many)."""
        return cls(source, relation, target) if relation.is_basic else cls(target, relation.inverse, source)

    def basic(self) -> "FixedRelation":
        """The same relation stated with a basic relation: ``b after a`` becomes ``a before b``."""
        return self if self.relation.is_basic else FixedRelation.stated_basic(self.source, self.relation, self.target)

    def to_dict(self) -> dict[str, str]:
        return {"from": self.source, "relation": self.relation.value, "to": self.target}


class ActionPairs(Sequence):
    """Read-only pairs of action names ``(names[first[k]], names[second[k]])``, a view in the networkx
    sense: the tuples are made when the pairs are first read (iterated, indexed, compared, printed).

    Step 1 removes the precedence of most pairs of a large unordered task (38,871 of the 44,850 pairs at
    300 actions in ``benchmarks/bench_core.py``). Making those tuples, and the garbage collections that so
    many new objects set off, took about half of ``infer`` there, for what only the text output and
    ``explain`` read. It equals any sequence of the same pairs (a tuple of tuples, as before), and pickles
    as that tuple.
    """

    __slots__ = ("_names", "_first", "_second", "_pairs")

    def __init__(self, names: tuple[str, ...], first: np.ndarray, second: np.ndarray):
        self._names, self._first, self._second = names, first, second
        self._pairs: tuple[tuple[str, str], ...] | None = None

    def pairs(self) -> tuple[tuple[str, str], ...]:
        """The pairs as a tuple (made once)."""
        if self._pairs is None:
            names = np.empty(len(self._names), dtype=object)
            names[:] = self._names
            self._pairs = tuple(zip(names[self._first].tolist(), names[self._second].tolist()))
        return self._pairs

    def __len__(self) -> int:
        return len(self._first)

    def __getitem__(self, k):  # type: ignore[override]
        return self.pairs()[k]

    def __iter__(self):
        return iter(self.pairs())

    def __eq__(self, other: object) -> bool:
        if isinstance(other, ActionPairs):
            return self.pairs() == other.pairs()
        return self.pairs() == tuple(other) if isinstance(other, (tuple, list)) else NotImplemented

    def __hash__(self) -> int:
        return hash(self.pairs())

    def __repr__(self) -> str:
        return repr(self.pairs())

    def __reduce__(self):
        return tuple, (self.pairs(),)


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

    @property
    def object(self) -> str | None:
        """The object the subtask handles: the one most of its actions handle (ties: the first by name),
        None when no action has one. Its name is the object most of its own actions handle, those no
        other subtask shares, made unique (``soy_milk_2``); the two differ only where shared actions
        outnumber its own."""
        return main_object(self.typed_actions)

    @property
    def typed_actions(self) -> tuple[Action, ...]:
        """Its actions as :class:`~ttm.action.Action` (verb and object)."""
        return tuple(Action.parse(a) for a in self.actions)

    def spans(self, action: str) -> bool:
        """Whether ``action`` spans another action of the subtask (:data:`SPANNING`): it is hold-like, as
        a ``hold bowl`` during the pour; a hold shared by several subtasks is held in each of them."""
        return any(self.relation(action, b) in SPANNING for b in self.actions if b != action)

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
    def from_dict(cls, d: Any) -> "Subtask":
        """Read one subtask of a ``ttm-structure/1`` document.

        Raises:
            Invalid: naming the field at fault.
        """
        fields(d, ("id", "actions", "threads", "kind"), ("name", "relations"))
        actions = tuple(checked_name(a, "an action", spaces=True) for a in array(d["actions"], "'actions'"))
        threads = tuple(tuple(checked_name(a, "an action", spaces=True) for a in array(t, "a thread"))
                        for t in array(d["threads"], "'threads'"))
        relations = []
        for r in array(d.get("relations", []), "'relations'"):
            fields(r, ("from", "relation", "to"))
            relation = r["relation"]
            if not isinstance(relation, str) or relation not in _RELATION_NAMES:
                raise Invalid(f"unknown relation {shown(relation)} (known: {', '.join(_RELATION_NAMES)})")
            source, target = (checked_name(r[k], repr(k), spaces=True) for k in ("from", "to"))
            relations.append(FixedRelation(source, parse_relation(relation), target))
        kind = d["kind"]
        if kind not in _KINDS:
            raise Invalid(f"'kind' must be one of {', '.join(_KINDS)}, got {shown(kind)}")
        sid = checked_name(d["id"], "'id'")
        return cls(id=sid, name=checked_name(d.get("name", sid), "'name'", spaces=True), actions=actions,
                   threads=threads, kind=kind, relations=tuple(relations))


_KINDS = ("unimanual", "bimanual", "multimanual")
_RELATION_NAMES = tuple(r.value for r in Relation)


@dataclass(frozen=True)
class TaskStructure:
    """Subtasks and the precedence between them (the ``ttm-structure/1`` document).

    Attributes:
        subtasks: in the most often demonstrated order (which respects the precedence).
        precedence: ``(a, b)`` subtask-id pairs meaning a before b, as the transitive reduction.
        left_out: actions inference did not use, with the reason (too little support, ...).
        removed_precedences: action pairs whose contradictory precedence step 1 removed (a tuple of pairs,
            or inference's :class:`ActionPairs`, which equals it).
    """

    subtasks: tuple[Subtask, ...]
    precedence: tuple[tuple[str, str], ...] = ()
    left_out: tuple[tuple[str, str], ...] = ()
    removed_precedences: Sequence[tuple[str, str]] = field(default=(), compare=False)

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

    def shared_actions(self) -> dict[str, tuple[Subtask, ...]]:
        """The actions in more than one subtask, each with those subtasks (in the structure's order)."""
        where: dict[str, list[Subtask]] = {}
        for s in self.subtasks:
            for a in s.actions:
                where.setdefault(a, []).append(s)
        return {a: tuple(ss) for a, ss in where.items() if len(ss) > 1}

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
    def from_dict(cls, d: Any) -> "TaskStructure":
        """Read a ``ttm-structure/1`` document (a closure is reduced again).

        Raises:
            InputError: for another format tag, a malformed subtask, a relation to an unknown subtask or
                a cyclic order.
        """
        if not isinstance(d, dict) or d.get("format") != STRUCTURE_FORMAT:
            got = d.get("format") if isinstance(d, dict) else type(d).__name__
            raise InputError(f"not a {STRUCTURE_FORMAT} document (format: {shown(got)})")
        item = "the document"
        try:
            fields(d, ("format", "subtasks"), ("subtask_relations", "left_out"))
            subtasks = []
            for k, sub in enumerate(array(d["subtasks"], "'subtasks'")):
                item = f"subtask {k}"
                subtasks.append(Subtask.from_dict(sub))
            edges = []
            for k, r in enumerate(array(d.get("subtask_relations", []), "'subtask_relations'")):
                item = f"subtask relation {k}"
                fields(r, ("from", "to"), ("relation",))
                if r.get("relation", "before") != "before":
                    raise Invalid(f"subtasks are related by 'before' only, got {shown(r['relation'])}")
                edges.append((checked_name(r["from"], "'from'"), checked_name(r["to"], "'to'")))
            left_out = []
            for k, x in enumerate(array(d.get("left_out", []), "'left_out'")):
                item = f"left-out action {k}"
                fields(x, ("action", "reason"))
                left_out.append((checked_name(x["action"], "'action'", spaces=True), checked_name(x["reason"], "'reason'", spaces=True)))
        except Invalid as e:
            raise InputError(f"{item}: {e}") from None
        ids = {s.id for s in subtasks}
        if len(ids) < len(subtasks):
            raise InputError(f"subtask ids repeat: {', '.join(sorted(s.id for s in subtasks))}")
        unknown = sorted({x for e in edges for x in e} - ids)
        if unknown:
            raise InputError(f"subtask_relations name unknown subtasks: {', '.join(map(str, unknown))}")
        g = nx.DiGraph(edges)
        g.add_nodes_from(ids)
        if not nx.is_directed_acyclic_graph(g):
            raise InputError(f"subtask_relations form a cycle: {' -> '.join(a for a, _ in nx.find_cycle(g))}")
        return cls(
            subtasks=tuple(subtasks),
            precedence=tuple(sorted(nx.transitive_reduction(g).edges)),
            left_out=tuple(left_out),
        )
