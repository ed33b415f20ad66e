"""A selector that runs any admissible subtask: the learned temporal constraints as a py_trees composite.

The paper executes a learned task model by proposing "action candidates which do not violate any
temporal constraint until all actions are executed" and falls back to another candidate when one fails
(Section V-C: the cereal bars are not visible, so the robot clears the soy milk first, then the cereal
bars, then the rusk). :class:`AdmissibleSubtaskSelector` is that loop as a composite:

* a child is **admissible** when it is not done, every child that must precede it is done, it is not
  deferred and it has attempts left;
* a RUNNING child keeps being ticked (no preemption between subtasks);
* when no child runs, the first admissible child by ``order`` is ticked in the same tick;
* SUCCESS marks the child done and makes every deferred child admissible again (the world changed),
  in the same tick;
* FAILURE defers the child with its reason (the first feedback message down its subtree's current
  path) and the next admissible child is tried in the same tick; when nothing else is admissible,
  deferred children are retried directly, on the next tick (a failed child is tried again in the same
  tick only after another child's success, so a tick ends after at most ``retries`` tries per child);
* each child has ``retries`` attempts in all;
* optionally (beyond the paper), ``max_concurrent`` children run at once when the arms they declare
  (their ``hands`` attribute, see :func:`hands_needed`) are free: two unimanual subtasks, one per arm.
  A deferred child is retried directly only when no child runs;
* the selector succeeds when every child is done, and fails with a message starting with
  ``"deadlock"`` when pending children remain but none can run: for example
  ``"deadlock: cereal_bars failed 3 times (not visible); rusk waits for soy_milk"``.

Constraints are a :class:`~ttm.structure.TaskStructure` (children matched to subtasks by subtask name or
id), a :class:`networkx.DiGraph` over child names (an edge a -> b means a before b), or a callable
returning either. A callable is called again at every new choice, so a model updated mid-run (a new
demonstration, a ``forbid``) changes the next choice, never the running child. Constraint nodes that
name no child (a subtask new to an updated model) do not block anything themselves, but precedence
through them holds (a -> x -> b still orders a before b). Static constraints must match the children:
a node that names no child is reported at construction (it is most likely a typo).

Blackboard: the records are written, whenever they change, under ``namespace`` (default
``/admissible/<name>``, the selector's name with every character but letters, digits and ``_`` replaced
by ``_``):

========== =================================================================
key        value
========== =================================================================
done       list of child names, in the order they succeeded
deferred   dict child name -> reason, the children waiting for the world to change
attempts   dict child name -> attempts started
failures   dict child name -> reason of its last failure
running    list of the running children's names (one, or up to ``max_concurrent``)
========== =================================================================

The same records are properties of the selector (:attr:`~AdmissibleSubtaskSelector.done`, ...).
"""

from __future__ import annotations

import re
import typing
from dataclasses import dataclass

import networkx as nx
import py_trees
from py_trees.common import Status

from ttm.structure import TaskStructure

Constraints = typing.Union[TaskStructure, nx.DiGraph]
ConstraintSource = typing.Union[Constraints, typing.Callable[[], Constraints]]
Order = typing.Union[typing.Sequence[str], typing.Callable[[str], typing.Any]]

BLACKBOARD_NAMESPACE = "/admissible"
"""Parent namespace of every selector's records (``/admissible/<name>/done``, ...)."""

RECORD_KEYS = ("done", "deferred", "attempts", "failures", "running")
"""The record keys each selector writes to its blackboard namespace."""


def default_namespace(name: str) -> str:
    """The blackboard namespace of a selector called ``name``: ``/admissible/<name>``, sanitised."""
    return f"{BLACKBOARD_NAMESPACE}/{re.sub(r'[^A-Za-z0-9_]', '_', name) or '_'}"


@dataclass(frozen=True)
class _Compiled:
    """Constraints restricted to the children, ready for a cheap admissibility test per choice.

    Attributes:
        names: the child names the constraints were compiled for, in child order.
        before: per child, the children that must be done before it (transitively, also through nodes
            that name no child); a child on a cycle lists itself, so it is never admissible.
        rank: per child, its position in the most often demonstrated order (TaskStructure only).
        alias: subtask id -> child name, so an ``order`` may name subtasks by id.
        external: constraint nodes that name no child.
        position: child name -> its index among the children.
    """

    names: tuple[str, ...]
    before: dict[str, frozenset[str]]
    rank: dict[str, int]
    alias: dict[str, str]
    external: frozenset[str]
    position: dict[str, int]


def _compile(graph: nx.DiGraph, names: tuple[str, ...], rank: dict[str, int], alias: dict[str, str]) -> _Compiled:
    present = set(names)
    on_cycle = {n for scc in nx.strongly_connected_components(graph) if len(scc) > 1 for n in scc}
    on_cycle |= {n for n in nx.nodes_with_selfloops(graph)}
    before = {}
    for n in names:
        if n in graph:
            ancestors = nx.ancestors(graph, n) & present
            before[n] = frozenset(ancestors | {n}) if n in on_cycle else frozenset(ancestors)
        else:
            before[n] = frozenset()
    position = {n: i for i, n in enumerate(names)}
    return _Compiled(names, before, rank, alias, frozenset(set(graph.nodes) - present), position)


def _structure_graph(structure: TaskStructure, names: tuple[str, ...]) -> tuple[nx.DiGraph, dict[str, int], dict[str, str]]:
    """The precedence of ``structure`` over child names (unmatched subtasks keep their id)."""
    present = set(names)
    alias = {}
    for s in structure.subtasks:
        alias[s.id] = s.name if s.name in present else s.id
    graph = nx.DiGraph()
    graph.add_nodes_from(alias.values())
    graph.add_edges_from((alias[a], alias[b]) for a, b in structure.precedence)
    rank = {alias[s.id]: i for i, s in enumerate(structure.subtasks) if alias[s.id] in present}
    return graph, rank, alias


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def hands_needed(behaviour: py_trees.behaviour.Behaviour, every: int) -> int:
    """The arms a child declares in its ``hands`` attribute; a child that declares none needs ``every`` arm."""
    hands = getattr(behaviour, "hands", None)
    return hands if isinstance(hands, int) and not isinstance(hands, bool) else every


def failure_reason(behaviour: py_trees.behaviour.Behaviour) -> str:
    """Why ``behaviour`` failed: the first feedback message along its current path, from the top down."""
    node: py_trees.behaviour.Behaviour | None = behaviour
    while node is not None:
        if node.feedback_message:
            return node.feedback_message
        if isinstance(node, py_trees.decorators.Decorator):
            node = node.decorated
        else:
            node = getattr(node, "current_child", None)
    return f"{behaviour.name} failed without a message"


class AdmissibleSubtaskSelector(py_trees.composites.Selector):
    """Ticks any child whose predecessors are done, falling back to another one when a child fails.

    A subclass of :class:`py_trees.composites.Selector` with memory, so every py_trees display draws it
    as a selector. See the module documentation for the semantics and the blackboard records.

    Args:
        name: the behaviour name; also names the blackboard namespace.
        constraints: a TaskStructure, a DiGraph over child names, or a callable returning either,
            called again at every new choice.
        children: the subtask subtrees; names must be unique (they are the keys of every record).
        order: which admissible child to prefer: a list of child names (or subtask ids; unlisted
            children come after the listed ones) or a key function ``name -> sortable`` called at each
            choice. Ties, and the default, follow the most often demonstrated order of a TaskStructure,
            then the child name.
        retries: attempts each child gets in all (>= 1).
        namespace: the blackboard namespace of the records (default :func:`default_namespace`; give
            selectors of the same name distinct namespaces).
        max_concurrent: how many children may run at once (beyond the paper; default 1). With more
            than one, a child starts only when the arms it declares (:func:`hands_needed`) are free.
        hands: the robot's arms, shared by concurrent children.

    Raises:
        ValueError: for duplicate child names, ``retries``, ``max_concurrent`` or ``hands`` below 1, static
            constraints naming a subtask that is no child, or (with ``max_concurrent > 1``) a child that
            declares more arms than ``hands``.
        TypeError: for constraints of another type.
    """

    def __init__(
        self,
        name: str,
        constraints: ConstraintSource,
        children: typing.Sequence[py_trees.behaviour.Behaviour] | None = None,
        order: Order | None = None,
        retries: int = 3,
        namespace: str | None = None,
        max_concurrent: int = 1,
        hands: int = 2,
    ):
        super().__init__(name=name, memory=True, children=children)
        if isinstance(retries, bool) or not isinstance(retries, int) or retries < 1:
            raise ValueError(f"{name}: retries must be an integer >= 1, got {retries!r}")
        self.constraints = constraints
        self.order = order
        self.retries = retries
        if isinstance(max_concurrent, bool) or not isinstance(max_concurrent, int) or max_concurrent < 1:
            raise ValueError(f"{name}: max_concurrent must be an integer >= 1, got {max_concurrent!r}")
        self.max_concurrent = max_concurrent
        if isinstance(hands, bool) or not isinstance(hands, int) or hands < 1:
            raise ValueError(f"{name}: hands must be an integer >= 1, got {hands!r}")
        self.hands = hands
        if max_concurrent > 1:  # a child that needs more arms than the robot has could never start
            greedy = [f"{c.name} ({hands_needed(c, hands)})" for c in self.children if hands_needed(c, hands) > hands]
            if greedy:
                raise ValueError(f"{name}: children need more than the robot's {_plural(hands, 'arm')}: {', '.join(greedy)}")
        self.namespace = namespace or default_namespace(name)
        self._blackboard = self.attach_blackboard_client(name=name, namespace=self.namespace)
        for key in RECORD_KEYS:
            self._blackboard.register_key(key, access=py_trees.common.Access.WRITE)
        self._cache_key: typing.Any = None
        self._cache_source: typing.Any = None
        self._precedence: tuple[_Compiled | None, list[tuple[str, str]]] = (None, [])
        self._compiled: _Compiled | None = None
        self._reset_records()
        if not callable(constraints):
            compiled = self._constraints()
            if compiled.external:
                raise ValueError(
                    f"{name}: the constraints name {', '.join(sorted(map(str, compiled.external)))}, which "
                    f"match no child (children: {', '.join(compiled.names) or 'none'})"
                )

    # ------------------------------------------------------------------------------------------
    # Records
    # ------------------------------------------------------------------------------------------

    @property
    def done(self) -> tuple[str, ...]:
        """Names of the children done in this run, in the order they succeeded."""
        return tuple(self._done)

    @property
    def deferred(self) -> dict[str, str]:
        """Deferred children and why: they wait for another child to succeed (or for a direct retry)."""
        return dict(self._deferred)

    @property
    def attempts(self) -> dict[str, int]:
        """Attempts started per child in this run."""
        return dict(self._attempts)

    @property
    def failures(self) -> dict[str, str]:
        """The reason of each child's last failure in this run."""
        return dict(self._failures)

    @property
    def running(self) -> tuple[str, ...]:
        """The names of the running children (at most ``max_concurrent``), in the order they started."""
        return tuple(c.name for c in self._active)

    def exhausted(self) -> tuple[str, ...]:
        """Children that are not done and have spent all their attempts."""
        return tuple(n for n, k in self._attempts.items() if k >= self.retries and n not in self._done_set)

    def precedence(self) -> list[tuple[str, str]]:
        """The precedence between children as last read, as the transitive reduction (for displays)."""
        compiled = self._compiled or self._constraints()
        if self._precedence[0] is not compiled:
            closure = nx.DiGraph()
            closure.add_nodes_from(compiled.names)
            closure.add_edges_from((a, b) for b, before in compiled.before.items() for a in before if a != b)
            if nx.is_directed_acyclic_graph(closure):
                closure = nx.transitive_reduction(closure)
            self._precedence = (compiled, sorted(closure.edges))
        return list(self._precedence[1])

    def admissible(self) -> list[str]:
        """The admissible children now, in order of preference (this reads the constraints).

        Admissible: not done, not running, not deferred, every predecessor done, attempts left.
        """
        return self._candidates(self._constraints(), exclude=set(self.running), retry=False)

    def _reset_records(self) -> None:
        self._done: list[str] = []
        self._done_set: set[str] = set()
        self._deferred: dict[str, str] = {}
        self._attempts: dict[str, int] = {}
        self._failures: dict[str, str] = {}
        self._active: list[py_trees.behaviour.Behaviour] = []
        self._publish()

    def _publish(self) -> None:
        bb = self._blackboard
        bb.set("done", list(self._done))
        bb.set("deferred", dict(self._deferred))
        bb.set("attempts", dict(self._attempts))
        bb.set("failures", dict(self._failures))
        bb.set("running", [c.name for c in self._active])

    # ------------------------------------------------------------------------------------------
    # Constraints and choice
    # ------------------------------------------------------------------------------------------

    def _constraints(self) -> _Compiled:
        """Read the constraints (calling a callable) and compile them, reusing the last compilation."""
        source = self.constraints() if callable(self.constraints) else self.constraints
        names = tuple([c.name for c in self.children])
        if isinstance(source, TaskStructure):
            key: typing.Any = (id(source), names)
            if key == self._cache_key and source is self._cache_source:
                return self._compiled
            graph, rank, alias = _structure_graph(source, names)
        elif isinstance(source, nx.DiGraph):
            # a graph may be edited in place: key it by its adjacency (networkx's own dict, read only)
            adjacency = source._succ
            key = (tuple(adjacency), tuple(map(tuple, adjacency.values())), names)
            if key == self._cache_key:
                return self._compiled
            graph, rank, alias = source, {}, {}
        else:
            raise TypeError(
                f"{self.name}: constraints must be a TaskStructure or a networkx DiGraph "
                f"(or a callable returning one), got {type(source).__name__}"
            )
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise ValueError(f"{self.name}: child names must be unique (duplicates: {', '.join(dup)})")
        self._cache_key, self._cache_source = key, source
        self._compiled = _compile(graph, names, rank, alias)
        return self._compiled

    def _sort_key(self, compiled: _Compiled) -> typing.Callable[[str], typing.Any]:
        last = len(compiled.names)
        base = lambda n: (compiled.rank.get(n, last), n)  # noqa: E731
        if self.order is None:
            return base
        if callable(self.order):
            order = self.order
            return lambda n: (order(n), base(n))
        position: dict[str, int] = {}
        for i, n in enumerate(self.order):
            position.setdefault(compiled.alias.get(n, n), i)
        return lambda n: (position.get(n, len(position)), base(n))

    def _free(self, compiled: _Compiled) -> list[str]:
        """Pending children with attempts left whose predecessors are all done."""
        done, attempts, before, limit = self._done_set, self._attempts, compiled.before, self.retries
        pending = [n for n in compiled.names if n not in done]
        blocking = set(pending)
        return [n for n in pending if attempts.get(n, 0) < limit and before[n].isdisjoint(blocking)]

    def _candidates(self, compiled: _Compiled, exclude: set[str], retry: bool = True) -> list[str]:
        """Admissible children by preference; if none (and ``retry``), the deferred ones to retry directly."""
        free = [n for n in self._free(compiled) if n not in exclude]
        chosen = [n for n in free if n not in self._deferred] or (free if retry else [])
        return sorted(chosen, key=self._sort_key(compiled))

    # ------------------------------------------------------------------------------------------
    # Tick
    # ------------------------------------------------------------------------------------------

    def tick(self) -> typing.Iterator[py_trees.behaviour.Behaviour]:
        """Tick the running children, then choose admissible ones until enough run or none is left.

        Yields:
            the behaviours ticked, this one last.
        """
        self.logger.debug(f"{self.__class__.__name__}.tick()")
        if self.status != Status.RUNNING:
            for child in self.children:
                if child.status != Status.INVALID:
                    child.stop(Status.INVALID)
            self.current_child = None
            self._reset_records()
            self.initialise()
        queue = [c for c in self._active if c.status == Status.RUNNING and c.parent is self]
        changed = len(queue) != len(self._active)
        self._active = []
        ticked: set[str] = set()
        while True:
            if queue:
                child = queue.pop(0)
            else:
                child = self._choose(ticked)
                if child is None:
                    break
                self._attempts[child.name] = self._attempts.get(child.name, 0) + 1
                changed = True
            self.current_child = child
            ticked.add(child.name)
            yield from child.tick()
            if child.status == Status.RUNNING:
                self._active.append(child)
                continue
            changed = True
            if child.status == Status.SUCCESS:
                self._done.append(child.name)
                self._done_set.add(child.name)
                ticked -= self._deferred.keys()  # the world changed: what failed in this tick may work now
                self._deferred.clear()
            else:
                reason = failure_reason(child)
                self._deferred[child.name] = reason
                self._failures[child.name] = reason
        if self._active:
            self.current_child = self._active[0]
            self.status = Status.RUNNING
            if changed:  # the message depends on the records only
                self.feedback_message = self._running_message()
        else:
            self._finish()
        if changed:
            self._publish()
        yield self

    def _choose(self, ticked: set[str]) -> py_trees.behaviour.Behaviour | None:
        """The next child to start in this tick, if one may start and fits the free hands."""
        if len(self._active) >= self.max_concurrent:
            return None
        # while a child runs, a deferred one waits for it: its success may be what makes the retry work
        compiled = self._constraints()
        candidates = self._candidates(compiled, exclude=ticked, retry=not self._active)
        children = (self.children[compiled.position[n]] for n in candidates)
        if self.max_concurrent > 1:
            free = self.hands - sum(hands_needed(c, self.hands) for c in self._active)
            children = (c for c in children if hands_needed(c, self.hands) <= free)
        return next(children, None)

    def _finish(self) -> None:
        """Settle the status when no child runs and none can be started in this tick."""
        compiled = self._compiled or self._constraints()
        if all(n in self._done_set for n in compiled.names):
            self.feedback_message = f"all {_plural(len(self._done), 'subtask')} done: {', '.join(self._done)}"
            self.stop(Status.SUCCESS)
            return
        retry = self._candidates(compiled, exclude=set())
        if retry:  # children tried in this tick that may run again in the next
            self.current_child = None
            self.status = Status.RUNNING
            self.feedback_message = "retrying next tick: " + ", ".join(
                f"{n} ({self._deferred[n]})" if n in self._deferred else n for n in retry
            )
            return
        self.feedback_message = self._deadlock_message(compiled)
        self.stop(Status.FAILURE)

    def _running_message(self) -> str:
        running = f"{' and '.join(c.name for c in self._active)} running"
        if not self._deferred:
            return running
        return f"{running}; deferred: " + ", ".join(f"{n} ({r})" for n, r in self._deferred.items())

    def _deadlock_message(self, compiled: _Compiled) -> str:
        key = self._sort_key(compiled)
        pending_set = {n for n in compiled.names if n not in self._done_set}
        pending = sorted(pending_set, key=lambda n: (len(compiled.before[n] & pending_set), key(n)))
        parts = []
        for n in pending:
            if self._attempts.get(n, 0) >= self.retries:
                parts.append(f"{n} failed {_plural(self._attempts[n], 'time')} ({self._failures.get(n, 'no reason')})")
        for n in pending:
            if self._attempts.get(n, 0) >= self.retries:
                continue
            waits = (compiled.before[n] & pending_set) - {n}
            nearest = [a for a in waits if not any(a in compiled.before[b] for b in waits if b != a)] or list(waits)
            cycle = " (a cycle in the constraints)" if n in compiled.before[n] else ""
            parts.append(f"{n} waits for {', '.join(sorted(nearest, key=key)) or 'itself'}{cycle}")
        return "deadlock: " + "; ".join(parts)

    def stop(self, new_status: Status = Status.INVALID) -> None:
        """Stop, halting the running child on INVALID; the records stay readable until the next run.

        Args:
            new_status: the status this selector transitions to.
        """
        if new_status == Status.INVALID and self._active:
            self._active = []
            self._publish()
        super().stop(new_status)
