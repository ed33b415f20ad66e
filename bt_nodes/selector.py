"""The admissible-subtask composite: run every subtask, each as soon as the learned constraints admit it.

The paper executes a learned task model by proposing "action candidates which do not violate any
temporal constraint until all actions are executed" and falls back to another candidate when one fails
(Section V-C: the cereal bars are not visible, so the robot clears the soy milk first, then the cereal
bars, then the rusk). :class:`AdmissibleSubtaskSelector` (alias :data:`AdmissibleSubtasks`) is that
loop as a py_trees composite.

Contract: SUCCESS when every child is done, in an order the constraints admit; FAILURE only when
pending children remain and none can ever run again (the *deadlock*, explained in the feedback
message). Neither py_trees' Selector (the first success wins, the order is a priority) nor its
Sequence (the child order is the order, the first failure loses) has this contract, so this is a
:class:`py_trees.composites.Composite` of its own; :mod:`bt_nodes.display` draws it with its own symbol
``{&}`` in py_trees' text and DOT views.

* A child is **admissible** when it is pending (not done), every child that must precede it is done,
  it does not run, it has attempts left and it is not held back (below).
* A RUNNING child keeps being ticked (no preemption between subtasks). When fewer than
  ``max_concurrent`` children run, the first admissible child by ``order`` starts in the same tick,
  if the arms it needs (``arms_needed``) are free.
* SUCCESS marks the child done. The world changed: every held-back child is admissible again, in the
  same tick.
* FAILURE, with the child's ``feedback_message`` as the reason (a subtask subtree passes its failing
  leaf's message up; the selector never looks inside a child):

  - a **wait** (the reason starts with one of ``wait_reasons``, by default ``not visible`` and
    ``blocked``) while another child runs or is admissible **defers** the child: it spends no attempt
    and waits until the world changes. A child is deferred at most ``max_deferrals`` times; after that,
    and whenever nothing else can progress, a wait counts as a failure;
  - any other reason is a **failure** and spends an attempt (``retries`` in all). A failed child is not
    tried again at the same instant: only after the world changed (another child succeeded, or a
    postcondition changed), or, when no child runs, ``retry_delay`` after the failure on ``clock``.
  - the next admissible child is tried in the same tick.
* Postconditions (``done_when``: child name -> callable) are read at every choice: a pending child
  whose postcondition holds is done without running (a human co-worker did it); a done child whose
  postcondition held and stops holding is pending again.
* With nothing running and nothing admissible, deferred children are retried (their failure then
  counts); the selector fails when no pending child can ever run again, with a message starting with
  ``"deadlock"`` that names every pending child, for example
  ``"deadlock: cereal_bars failed 3 times (not visible); rusk waits for soy_milk"``.

Preemption: a higher-priority branch (a guard, a Parallel, a Timeout) stops the selector with INVALID.
The running children are halted; their attempts are recorded as ``interrupted`` and spend nothing.
With ``resume=True`` (the default) the records survive, so the next tick continues where the run was:
done children are never run again, as in py_trees' ``idioms.pick_up_where_you_left_off``.
``resume=False`` restores reset-on-stop. SUCCESS and FAILURE end a run; the next tick starts afresh.

Constraints are a :class:`~ttm.structure.TaskStructure` (children matched to subtasks by subtask name or
id), a :class:`networkx.DiGraph` over child names (an edge a -> b means a before b), or a callable
returning either. A callable is called again at every choice, so a model updated mid-run (a new
demonstration, a ``forbid``) changes the next choice, never a running child; a DiGraph edited in place
counts too. Children that no constraint names are unconstrained. Constraint nodes that name no child
are errors that say which: static constraints are checked at construction; a callable's first read of a
run raises :class:`ValueError` naming the unmatched subtasks and the children (most likely a typo, which
would silently change the order); a later read of the same run (a model that grew a subtask while the
robot works) logs one warning per new name and keeps precedence through it (a -> x -> b still orders a
before b).

The run's records (:attr:`~AdmissibleSubtaskSelector.done`, :attr:`~AdmissibleSubtaskSelector.history`,
...) and their blackboard keys are in :mod:`bt_nodes.records`: they are written by the tick (never by
``__init__``) under ``namespace`` (default :func:`default_namespace`, ``/admissible/<name>``).

Cost: a choice costs O(1) plus the children held back and the postconditions read (the free children are
kept sorted by preference: :mod:`bt_nodes.agenda`). Whether the constraints changed is O(1) too
(:mod:`bt_nodes.constraints`); a change costs one recompilation. A key-function ``order`` is called for
the free children at each choice. The feedback messages are composed by :mod:`bt_nodes.feedback`.
"""

from __future__ import annotations

import logging
import time
import typing

import py_trees
from py_trees.common import Status

from bt_nodes.agenda import Agenda
from bt_nodes.constraints import Compiled, ConstraintReader, Constraints, ConstraintSource, Order, reduced_precedence
from bt_nodes.feedback import deadlock_message, done_message, plural, retrying_message, running_message
from bt_nodes.records import BLACKBOARD_NAMESPACE, RECORD_KEYS, Attempt, Records, default_namespace

__all__ = [
    "AdmissibleSubtaskSelector", "AdmissibleSubtasks", "Attempt", "BLACKBOARD_NAMESPACE", "ConstraintSource",
    "Constraints", "Order", "RECORD_KEYS", "WAIT_REASONS", "default_namespace",
]

WAIT_REASONS = ("not visible", "blocked")
"""Default prefixes of the failure reasons that mean "wait until the world changes"."""

_log = logging.getLogger(__name__)
_RUNNING, _SUCCESS = Status.RUNNING, Status.SUCCESS
_NEVER = float("inf")  # the retry time of a failed child when ``retry_delay`` is None


def _positive(name: str, what: str, value: typing.Any, least: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise ValueError(f"{name}: {what} must be an integer >= {least}, got {value!r}")
    return value


class AdmissibleSubtaskSelector(Records, Agenda, py_trees.composites.Composite):
    """Runs every child, each as soon as its predecessors are done, falling back to another on failure.

    A :class:`py_trees.composites.Composite`, not a Selector or a Sequence: it succeeds when all children
    are done in any admissible order and fails only in a deadlock (see the module documentation for the
    semantics and the blackboard records).

    Args:
        name: the behaviour name; also names the blackboard namespace.
        constraints: a TaskStructure, a DiGraph over child names, or a callable returning either,
            called again at every choice.
        children: the subtask subtrees; names must be unique (they are the keys of every record).
        order: which admissible child to prefer: a list of child names (or subtask ids; unlisted
            children come after the listed ones) or a key function ``name -> sortable`` called at each
            choice. Ties, and the default, follow the most often demonstrated order of a TaskStructure,
            then the child name.
        retries: attempts each child may spend in all (>= 1).
        namespace: the blackboard namespace of the records (default :func:`default_namespace`).
        max_concurrent: how many children may run at once (beyond the paper; default 1).
        arms: the robot's arms, shared by concurrent children.
        arms_needed: child name -> the arms it needs; a child not listed needs every arm (so with
            ``max_concurrent > 1`` it runs alone).
        resume: keep the records when stopped with INVALID (preempted), to continue the run.
        done_when: child name -> postcondition, read at every choice.
        wait_reasons: failure reasons (by prefix) that defer instead of spending an attempt.
        max_deferrals: how often a child may be deferred (>= 0).
        retry_delay: ``clock`` time after a failure at which the child is retried when nothing runs
            and the world did not change (default 1.0; None: never by time alone).
        clock: the time of the tree (default :func:`time.monotonic`; a simulation passes its own), for
            ``retry_delay`` and the times of :class:`Attempt`.

    Raises:
        ValueError: for duplicate child names, a bad number, static constraints naming a subtask that
            is no child, ``arms_needed``/``done_when`` naming no child, a child that needs more arms than
            ``arms`` (with ``max_concurrent > 1``), or a namespace that another selector's name
            sanitises to.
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
        arms: int = 2,
        arms_needed: typing.Mapping[str, int] | None = None,
        resume: bool = True,
        done_when: typing.Mapping[str, typing.Callable[[], bool]] | None = None,
        wait_reasons: typing.Iterable[str] = WAIT_REASONS,
        max_deferrals: int = 10,
        retry_delay: float | None = 1.0,
        clock: typing.Callable[[], float] = time.monotonic,
    ):
        super().__init__(name=name, children=children)
        self.constraints = constraints
        self.order = order
        self.retries = _positive(name, "retries", retries)
        self.max_concurrent = _positive(name, "max_concurrent", max_concurrent)
        self.arms = _positive(name, "arms", arms)
        self.max_deferrals = _positive(name, "max_deferrals", max_deferrals, least=0)
        if retry_delay is not None and not retry_delay >= 0:
            raise ValueError(f"{name}: retry_delay must be >= 0 or None, got {retry_delay!r}")
        self.retry_delay = retry_delay
        self.resume = resume
        self.clock = clock
        self.wait_reasons = tuple(wait_reasons)
        self.arms_needed = {n: _positive(name, f"arms_needed[{n!r}]", k) for n, k in (arms_needed or {}).items()}
        self.done_when = dict(done_when or {})
        names = {c.name for c in self.children}
        for what, mapping in (("arms_needed", self.arms_needed), ("done_when", self.done_when)):
            unknown = sorted(set(mapping) - names)
            if unknown:
                raise ValueError(f"{name}: {what} names {', '.join(unknown)}, which match no child (children: {', '.join(sorted(names)) or 'none'})")
        if max_concurrent > 1:  # a child that needs more arms than the robot has could never start
            greedy = [f"{n} ({k})" for n, k in self.arms_needed.items() if k > arms]
            if greedy:
                raise ValueError(f"{name}: children need more than the robot's {plural(arms, 'arm')}: {', '.join(greedy)}")
        self.namespace = namespace or default_namespace(name)
        self._attach_records()
        self._reader = ConstraintReader(name, mark=f"bt_nodes.selector:{id(self)}")  # mark: our entry in a DiGraph's cache
        self._compiled: Compiled | None = None
        self._names: tuple[str, ...] | None = None
        self._precedence: tuple[Compiled | None, list[tuple[str, str]]] = (None, [])
        self._over = True  # no run yet: the first tick starts one
        self._new_run()
        if not callable(constraints):
            compiled = self._read()
            if compiled.external:
                raise ValueError(
                    f"{name}: the constraints name {', '.join(sorted(map(str, compiled.external)))}, which "
                    f"match no child (children: {', '.join(compiled.names) or 'none'})"
                )

    def exhausted(self) -> tuple[str, ...]:
        """Children that are not done and have spent all their attempts."""
        return tuple(n for n, k in self._attempts.items() if k >= self.retries and n not in self._done_set)

    def precedence(self) -> list[tuple[str, str]]:
        """The precedence between children as last read, as the transitive reduction (for displays)."""
        compiled = self._compiled or self._read()
        if self._precedence[0] is not compiled:
            self._precedence = (compiled, reduced_precedence(compiled))
        return list(self._precedence[1])

    def admissible(self) -> list[str]:
        """The admissible children now, in order of preference (this reads the constraints)."""
        self._read()
        return [n for n in self._preferred() if self._may_start(n, 0.0, timed=False)]

    # ------------------------------------------------------------------------------------------
    # Children: any change of the child list is noticed at the next choice
    # ------------------------------------------------------------------------------------------

    def add_child(self, child: py_trees.behaviour.Behaviour) -> typing.Any:  # noqa: D102 (py_trees' docstring)
        self._names = None
        return super().add_child(child)

    def remove_child(self, child: py_trees.behaviour.Behaviour) -> int:  # noqa: D102
        self._names = None
        return super().remove_child(child)

    def insert_child(self, child: py_trees.behaviour.Behaviour, index: int) -> typing.Any:  # noqa: D102
        self._names = None
        return super().insert_child(child, index)

    def replace_child(self, child: py_trees.behaviour.Behaviour, replacement: py_trees.behaviour.Behaviour) -> None:  # noqa: D102
        self._names = None
        super().replace_child(child, replacement)

    def remove_all_children(self) -> None:  # noqa: D102
        self._names = None
        super().remove_all_children()

    # ------------------------------------------------------------------------------------------
    # Constraints and choice
    # ------------------------------------------------------------------------------------------

    def _child_names(self) -> tuple[str, ...]:
        if self._names is None or len(self._names) != len(self.children):
            names = tuple(c.name for c in self.children)
            if len(set(names)) != len(names):
                dup = sorted({n for n in names if names.count(n) > 1})
                raise ValueError(f"{self.name}: child names must be unique (duplicates: {', '.join(dup)})")
            self._names = names
            self._by_name = {c.name: c for c in self.children}
        return self._names

    def _read(self) -> Compiled:
        """Read the constraints (calling a callable) and compile them, reusing the last compilation."""
        names = self._names
        if names is None or len(names) != len(self.children):
            names = self._child_names()
        compiled = self._reader.read(self.constraints, names)
        if compiled is not self._compiled:
            if callable(self.constraints) and compiled.external:
                self._unmatched(compiled)
            self._compiled = compiled
            self._rebuild()
        return compiled

    def _new_run(self) -> None:
        self._reset_records()
        self._reset_agenda()

    def _unmatched(self, compiled: Compiled) -> None:
        """A callable named subtasks that are no child: an error on a run's first read, a warning later."""
        external = sorted(map(str, compiled.external))
        message = (
            f"{self.name}: the constraints name {', '.join(external)}, which match no child "
            f"(children: {', '.join(compiled.names) or 'none'})"
        )
        if self._first_read:
            raise ValueError(message)
        new = [n for n in external if n not in self._warned]
        if new:
            self._warned.update(new)
            _log.warning("%s; precedence through them still holds", message)

    def _check_postconditions(self) -> bool:
        """Read every postcondition; True when one changed what is done."""
        changed = False
        running = {c.name for c in self._active}
        for n, holds in self.done_when.items():
            now, before = bool(holds()), self._postconditions.get(n, False)
            self._postconditions[n] = now
            if n not in self._waiting or n in running:
                continue
            if now and n not in self._done_set:
                self._mark_done(n, skipped=True)
                changed = True
            elif before and not now and n in self._done_set:
                self._mark_pending(n)
                changed = True
        return changed

    def _may_start(self, n: str, now: float, timed: bool = True) -> bool:
        """Admissible (``timed``: or a failed child whose retry time has come while nothing runs)."""
        if self._attempts.get(n, 0) >= self.retries:
            return False
        if self._irregular and not self._compiled.before[n] <= self._done_set:
            return False
        if n in self._held:
            return timed and self._retry_due(n, now)
        return True

    def _retry_due(self, n: str, now: float) -> bool:
        """A failed child is retried by time only while nothing runs, never in the tick it failed."""
        retry = self._held[n]
        return retry is not None and not self._active and now >= retry and self._failed_at.get(n) != self._tick

    def _fits(self, n: str) -> bool:
        used = sum(self.arms_needed.get(c.name, self.arms) for c in self._active)
        return self.arms_needed.get(n, self.arms) <= self.arms - used

    def _choose(self, now: float) -> py_trees.behaviour.Behaviour | None:
        """The next child to start in this tick, if one may start and fits the free arms."""
        if len(self._active) >= self.max_concurrent:
            return None
        names = self._names
        if names is None or len(names) != len(self.children) or not self._reader.current(self.constraints, names):
            self._read()  # (static constraints that did not change, for the same children, need no reading)
        if self.done_when:
            self._check_postconditions()
        single = self.max_concurrent == 1
        if not callable(self.order) and not self._irregular:  # the hot path: the free list is in preference order
            ranked, attempts, held, limit = self._ranked, self._attempts, self._held, self.retries
            for pos, i in enumerate(self._free):
                n = ranked[i]
                if attempts.get(n, 0) >= limit or n in held and not self._retry_due(n, now):
                    continue
                if single or self._fits(n):
                    del self._free[pos]
                    return self._by_name[n]
        else:
            for n in self._preferred():
                if self._may_start(n, now) and (single or self._fits(n)):
                    self._unfree(n)
                    return self._by_name[n]
        if self._active or any(t is not None and t != _NEVER for t in self._held.values()):
            return None
        # nothing runs and nothing can start: a waiting child is tried again (its failure then counts)
        for n in self._preferred():
            if self._held.get(n, 0.0) is None and self._failed_at.get(n) != self._tick and self._attempts.get(n, 0) < self.retries \
                    and (not self._irregular or self._compiled.before[n] <= self._done_set):
                self._unfree(n)
                return self._by_name[n]
        return None

    # ------------------------------------------------------------------------------------------
    # Tick
    # ------------------------------------------------------------------------------------------

    def tick(self) -> typing.Iterator[py_trees.behaviour.Behaviour]:
        """Tick the running children, then start admissible ones until enough run or none is left.

        Yields:
            the behaviours ticked, this one last.
        """
        self.logger.debug(f"{self.__class__.__name__}.tick()")
        if self.status != Status.RUNNING:
            if self._over or not self.resume:
                for child in self.children:
                    if child.status != Status.INVALID:
                        child.stop(Status.INVALID)
                if self._tick:  # records of an earlier run (fresh ones, from __init__, are kept)
                    self._new_run()
                self._over = False
            self.current_child = None
            self.initialise()
            self.status = Status.RUNNING  # entered: an exception below leaves a run to resume
            changed = True  # the records of a new (or resumed) run are published at the end of this tick
        else:
            changed = False
        self._tick += 1
        now = self.clock()
        for child in list(self._active):  # a raising child leaves every other one running, as it was
            if child.parent is not self or child.status != Status.RUNNING:  # removed or halted from outside
                self._end(child, "interrupted", "halted from outside the selector", now)
                changed = True
                continue
            self.current_child = child
            yield from child.tick()
            if child.status is not _RUNNING:
                self._settle(child, now)
                changed = True
        attempts, started, active = self._attempts, self._started, self._active
        while (child := self._choose(now)) is not None:
            n = child.name
            attempts[n] = attempts.get(n, 0) + 1
            if n in self._held:
                del self._held[n]
                self._waits_changed = True
            started[n] = (self._tick, now)
            active.append(child)
            changed = True
            self.current_child = child
            yield from child.tick()
            if child.status is not _RUNNING:
                self._settle(child, now)
        self._first_read = False
        if self._active:
            self.current_child = self._active[0]
            if changed:
                self.feedback_message = running_message((c.name for c in self._active), self._held, self._reasons)
        else:
            self._finish(now)
        if changed or self.status != Status.RUNNING:
            self._publish()
        yield self

    def _end(self, child: py_trees.behaviour.Behaviour, status: str, reason: str, now: float) -> None:
        """Close the running attempt of ``child`` in the history; deferred and interrupted ones spend nothing."""
        self._active.remove(child)
        n = child.name
        start_tick, start_time = self._started.pop(n)
        self._history.append(Attempt(n, start_tick, self._tick, status, reason, start_time, now))
        if status != "success":
            self._refree(n)
            if status != "failure":  # a wait or an interruption spends nothing
                self._attempts[n] -= 1
                if not self._attempts[n]:
                    del self._attempts[n]

    def _settle(self, child: py_trees.behaviour.Behaviour, now: float) -> None:
        """Record how a child's attempt ended: done, deferred (a wait) or failed (held back until a retry)."""
        n = child.name
        if child.status is _SUCCESS:  # the hot path: _end(child, "success", "", now) inlined
            self._active.remove(child)
            start_tick, start_time = self._started.pop(n)
            self._history.append(Attempt(n, start_tick, self._tick, "success", "", start_time, now))
            self._mark_done(n)
            return
        reason = child.feedback_message or f"{n} failed without a message"
        others = len(self._active) > 1 or any(m != n and self._may_start(m, 0.0, timed=False) for m in self._preferred())
        wait = others and reason.startswith(self.wait_reasons) and self._deferrals.get(n, 0) < self.max_deferrals
        self._end(child, "deferred" if wait else "failure", reason, now)
        self._reasons[n] = reason
        self._failed_at[n] = self._tick
        self._waits_changed = True
        if wait:
            self._deferrals[n] = self._deferrals.get(n, 0) + 1
            self._held[n] = None
        else:
            self._failures[n] = reason
            spent = self._attempts.get(n, 0) >= self.retries
            self._held[n] = now + self.retry_delay if self.retry_delay is not None and not spent else _NEVER

    def _finish(self, now: float) -> None:
        """Settle the status when no child runs and none can be started in this tick."""
        compiled = self._compiled
        if len(self._done_set) == len(compiled.names) and all(n in self._done_set for n in compiled.names):
            self.current_child = None
            self.feedback_message = done_message(self._done)
            self.stop(Status.SUCCESS)
            return
        later = [n for n in self._preferred() if self._attempts.get(n, 0) < self.retries
                 and self._held.get(n, 0.0) != _NEVER and (not self._irregular or compiled.before[n] <= self._done_set)]
        if later:  # children tried in this tick, or failed, that run again in a later tick
            self.current_child = None
            self.feedback_message = retrying_message(later, self._held, self._reasons, now)
            return
        self.feedback_message = deadlock_message(compiled, self._done_set, self._attempts, self._deferrals, self._reasons, self._sort_key())
        self.stop(Status.FAILURE)

    def stop(self, new_status: Status = Status.INVALID) -> None:
        """Stop; on INVALID (preempted) halt the running children, recorded as interrupted.

        With ``resume`` the records survive an INVALID stop and the next tick continues the run;
        SUCCESS and FAILURE end the run (the records stay readable until the next one starts).

        Args:
            new_status: the status this selector transitions to.
        """
        if new_status == Status.INVALID and self._active:
            now = self.clock()
            for child in list(self._active):
                self._end(child, "interrupted", "preempted", now)
            self._publish()
        elif new_status in (Status.SUCCESS, Status.FAILURE):
            self._over = True
        super().stop(new_status)


AdmissibleSubtasks = AdmissibleSubtaskSelector
"""The clearer name of the same composite: every subtask, each as soon as it is admissible."""

