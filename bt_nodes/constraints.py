"""The admissible-subtask selector's constraints: a live model, compiled over the children once per change.

Constraints are a :class:`~ttm.structure.TaskStructure` (children matched to subtasks by subtask name or
id), a :class:`networkx.DiGraph` over child names (an edge a -> b means a before b), or a callable
returning either, called again at every choice. :class:`ConstraintReader` tells in O(1) whether what it
reads is what it compiled last: a TaskStructure is compared by identity, then by value; a DiGraph is
marked in its ``__networkx_cache__``, which networkx empties on every edit of the graph (a graph without
one is compared by its adjacency, read through the public ``succ``). A change costs one compilation,
:func:`_compile`: per child, every child that must be done before it and its direct predecessors and
successors among the children, walking through constraint nodes that name no child (``external``).
"""

from __future__ import annotations

import typing
from dataclasses import dataclass

import networkx as nx

from ttm.structure import TaskStructure

Constraints = typing.Union[TaskStructure, nx.DiGraph]
ConstraintSource = typing.Union[Constraints, typing.Callable[[], Constraints]]
Order = typing.Union[typing.Sequence[str], typing.Callable[[str], typing.Any]]


@dataclass(frozen=True)
class Compiled:
    """Constraints restricted to the children.

    Attributes:
        names: the child names the constraints were compiled for, in child order.
        before: per child, the children that must be done before it (transitively, also through nodes
            that name no child); a child on a cycle lists itself, so it is never admissible.
        succ: per child, the children it directly precedes (through nodes that name no child); a
            child's count of pending direct predecessors is updated along these when it is done.
        pred: per child, the children that directly precede it (a child on a cycle lists its whole cycle,
            itself included, so its count never reaches zero).
        rank: per child, its position in the most often demonstrated order (TaskStructure only).
        alias: subtask id -> child name, so an ``order`` may name subtasks by id.
        external: constraint nodes that name no child.
    """

    names: tuple[str, ...]
    before: dict[str, frozenset[str]]
    succ: dict[str, tuple[str, ...]]
    pred: dict[str, tuple[str, ...]]
    rank: dict[str, int]
    alias: dict[str, str]
    external: frozenset[str]


class ConstraintReader:
    """The constraints as last read and compiled, for one selector's children.

    Args:
        name: the selector's name, for the error on constraints of another type.
        mark: the selector's key in a DiGraph's ``__networkx_cache__`` (present while the graph is unedited).
    """

    def __init__(self, name: str, mark: str):
        self.name, self.mark = name, mark
        self.source: typing.Any = None
        self.compiled: Compiled | None = None
        self._fingerprint: typing.Any = None

    def current(self, constraints: ConstraintSource, names: tuple[str, ...]) -> bool:
        """Whether static ``constraints`` are known unchanged since the last compilation for ``names``,
        without reading them (a callable must always be read)."""
        source, compiled = self.source, self.compiled
        return not callable(constraints) and compiled is not None and compiled.names is names and constraints is source \
            and (isinstance(source, TaskStructure) or self.mark in getattr(source, "__networkx_cache__", ()))

    def read(self, constraints: ConstraintSource, names: tuple[str, ...]) -> Compiled:
        """The constraints (a callable is called) compiled for ``names``: the last compilation when unchanged.

        Raises:
            TypeError: for constraints of another type.
        """
        source = constraints() if callable(constraints) else constraints
        compiled = self.compiled
        if compiled is not None and compiled.names is names:  # the same children: are these the same constraints?
            if isinstance(source, TaskStructure):
                if source is self.source or source == self.source:
                    return compiled
            elif source is self.source:
                cache = getattr(source, "__networkx_cache__", None)
                if isinstance(cache, dict):  # networkx clears it on every edit of the graph: an O(1) test
                    if self.mark in cache:
                        return compiled
                elif self._fingerprint == _adjacency(source):
                    return compiled
        if isinstance(source, TaskStructure):
            graph, rank, alias = _structure_graph(source, names)
        elif isinstance(source, nx.DiGraph):
            graph, rank, alias = source, {}, {}
        else:
            raise TypeError(
                f"{self.name}: constraints must be a TaskStructure or a networkx DiGraph "
                f"(or a callable returning one), got {type(source).__name__}"
            )
        compiled = _compile(graph, names, rank, alias)
        self.source, self.compiled = source, compiled
        if isinstance(source, nx.DiGraph):
            cache = getattr(source, "__networkx_cache__", None)
            if isinstance(cache, dict):
                cache[self.mark] = True
            else:
                self._fingerprint = _adjacency(source)
        return compiled


def _adjacency(graph: nx.DiGraph) -> tuple:
    return tuple(graph.succ), tuple(map(tuple, graph.succ.values()))


def preference(compiled: Compiled, order: Order | None) -> typing.Callable[[str], typing.Any]:
    """The sort key of the children by preference: ``order`` (a list of child names or subtask ids, or a
    key function), then the most often demonstrated order of a TaskStructure, then the child name."""
    last = len(compiled.names)
    base = lambda n: (compiled.rank.get(n, last), n)  # noqa: E731
    if order is None:
        return base
    if callable(order):
        return lambda n: (order(n), base(n))
    position: dict[str, int] = {}
    for i, n in enumerate(order):
        position.setdefault(compiled.alias.get(n, n), i)
    return lambda n: (position.get(n, len(position)), base(n))


def reduced_precedence(compiled: Compiled) -> list[tuple[str, str]]:
    """The precedence between the children as the transitive reduction (the closure if it has a cycle)."""
    closure = nx.DiGraph()
    closure.add_nodes_from(compiled.names)
    closure.add_edges_from((a, b) for b, before in compiled.before.items() for a in before if a != b)
    if nx.is_directed_acyclic_graph(closure):
        closure = nx.transitive_reduction(closure)
    return sorted(closure.edges)


def _compile(graph: nx.DiGraph, names: tuple[str, ...], rank: dict[str, int], alias: dict[str, str]) -> Compiled:
    present = set(names)
    # ancestors per strongly connected component, in topological order: one pass over the condensation
    dag = nx.condensation(graph)
    members = nx.get_node_attributes(dag, "members")
    cyclic = {c for c, m in members.items() if len(m) > 1} | {dag.graph["mapping"][n] for n in nx.nodes_with_selfloops(graph)}
    above: dict[int, frozenset] = {}
    for c in nx.topological_sort(dag):
        up = set(members[c]) if c in cyclic else set()
        for p in dag.pred[c]:
            up |= above[p] | members[p]
        above[c] = frozenset(up)
    mapping = dag.graph["mapping"]
    before = {n: above[mapping[n]] & present if n in mapping else frozenset() for n in names}
    # direct predecessors among the children, walking back through nodes that name no child
    pred: dict[str, tuple[str, ...]] = {}
    for n in names:
        if n not in graph:
            pred[n] = ()
            continue
        if n in before[n]:  # on a cycle: it waits for itself, so it is never admissible
            pred[n] = tuple(before[n])
            continue
        found, seen, stack = set(), set(), list(graph.pred[n])
        while stack:
            p = stack.pop()
            if p in seen:
                continue
            seen.add(p)
            if p in present:
                found.add(p)
            else:
                stack.extend(graph.pred[p])
        pred[n] = tuple(found)
    succ: dict[str, list[str]] = {n: [] for n in names}
    for n, ps in pred.items():
        for p in ps:
            succ[p].append(n)
    return Compiled(names, before, {n: tuple(v) for n, v in succ.items()}, pred, rank, alias, frozenset(set(graph.nodes) - present))


def _structure_graph(structure: TaskStructure, names: tuple[str, ...]) -> tuple[nx.DiGraph, dict[str, int], dict[str, str]]:
    """The precedence of ``structure`` over child names (unmatched subtasks keep their id)."""
    present = set(names)
    alias = {s.id: s.name if s.name in present else s.id for s in structure.subtasks}
    graph = nx.DiGraph()
    graph.add_nodes_from(alias.values())
    graph.add_edges_from((alias[a], alias[b]) for a, b in structure.precedence)
    rank = {alias[s.id]: i for i, s in enumerate(structure.subtasks) if alias[s.id] in present}
    return graph, rank, alias
