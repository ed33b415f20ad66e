"""What the admissible-subtask selector records of a run, and where it publishes it.

Every attempt at a child ends as one :class:`Attempt` in the run's history. The records are written by
the tick (never by ``__init__``) under the selector's ``namespace`` (default ``/admissible/<name>``, every
character but letters, digits and ``_`` replaced by ``_``; two selectors whose different names sanitise to
one namespace are refused):

=========== ==================================================================
key         value
=========== ==================================================================
done        list of child names, in the order they became done
skipped     list of the done children whose postcondition held before they ran
deferred    dict child name -> reason, the children waiting for the world to change
deferrals   dict child name -> times deferred
attempts    dict child name -> attempts spent (started, not deferred, not interrupted)
failures    dict child name -> reason of its last failure
retry_at    dict child name -> the ``clock`` time of its retry, for failed children
running     list of the running children's names, in the order they started
history     tuple of :class:`Attempt`, every attempt of the run in the order it ended
=========== ==================================================================

The same records are properties of the selector (:attr:`Records.done`, ...), from :class:`Records`.
"""

from __future__ import annotations

import dataclasses
import re
import typing
from dataclasses import dataclass

import py_trees

BLACKBOARD_NAMESPACE = "/admissible"
"""Parent namespace of every selector's records (``/admissible/<name>/done``, ...)."""

RECORD_KEYS = ("done", "skipped", "deferred", "deferrals", "attempts", "failures", "retry_at", "running", "history")
"""The record keys each selector writes to its blackboard namespace."""


def default_namespace(name: str) -> str:
    """The blackboard namespace of a selector called ``name``: ``/admissible/<name>``, sanitised."""
    return f"{BLACKBOARD_NAMESPACE}/{re.sub(r'[^A-Za-z0-9_]', '_', name) or '_'}"


@dataclass(frozen=True, slots=True)
class Attempt:
    """One attempt at a child, from the tick it started to the tick it ended.

    Attributes:
        child: the child's name.
        start_tick, end_tick: the selector's ticks of this run (from 1).
        status: ``success``, ``failure`` (an attempt spent), ``deferred`` (a wait: no attempt spent) or
            ``interrupted`` (halted by a preemption: no attempt spent).
        reason: the child's feedback message on failure or deferral, why it was interrupted otherwise.
        start_time, end_time: the selector's ``clock`` at the start and at the end.
    """

    child: str
    start_tick: int
    end_tick: int
    status: str
    reason: str
    start_time: float
    end_time: float


def _fast_init(fields: tuple[str, ...]) -> typing.Callable[..., None]:
    """An ``__init__`` for a frozen slots dataclass that writes its slots directly.

    The generated one calls ``object.__setattr__`` once per field (about 2 us for :class:`Attempt`,
    here 0.6 us); the selector builds one record per attempt in its hot path. Freezing is unchanged:
    assignment after construction still raises ``FrozenInstanceError``.
    """
    setters = [getattr(Attempt, f).__set__ for f in fields]
    s0, s1, s2, s3, s4, s5, s6 = setters

    def __init__(self, child, start_tick, end_tick, status, reason, start_time, end_time):  # noqa: N807
        s0(self, child)
        s1(self, start_tick)
        s2(self, end_tick)
        s3(self, status)
        s4(self, reason)
        s5(self, start_time)
        s6(self, end_time)

    return __init__


Attempt.__init__ = _fast_init(tuple(f.name for f in dataclasses.fields(Attempt)))


class Records:
    """The run's records of a selector (a mixin of :class:`~bt_nodes.selector.AdmissibleSubtaskSelector`,
    which keeps them): read-only properties, reset at the start of a run, published to the blackboard.

    A held-back child is in ``_held``: the ``clock`` time of its retry after a failure, None while it
    waits (deferred) for the world to change.
    """

    name: str
    namespace: str

    def _attach_records(self) -> None:
        """Claim :attr:`namespace` and register the record keys (:data:`RECORD_KEYS`) for writing.

        Raises:
            ValueError: when a selector of another name writes that namespace already (names that sanitise alike).
        """
        meta = py_trees.blackboard.Blackboard.metadata.get(f"{self.namespace}/done")
        for writer in meta.write if meta else ():
            other = py_trees.blackboard.Blackboard.clients.get(writer)
            if other is not None and other != self.name:
                raise ValueError(
                    f"selectors {other!r} and {self.name!r} would share the blackboard namespace {self.namespace}; "
                    "give one of them another name or namespace="
                )
        self._blackboard = self.attach_blackboard_client(name=self.name, namespace=self.namespace)
        for key in RECORD_KEYS:
            self._blackboard.register_key(key, access=py_trees.common.Access.WRITE)

    @property
    def done(self) -> tuple[str, ...]:
        """Names of the children done in this run, in the order they became done."""
        return tuple(self._done)

    @property
    def skipped(self) -> tuple[str, ...]:
        """The done children whose postcondition held before they ran (done by someone else)."""
        return tuple(n for n in self._done if n in self._skipped)

    @property
    def deferred(self) -> dict[str, str]:
        """Children waiting for the world to change, and why."""
        return {n: self._reasons[n] for n, t in self._held.items() if t is None}

    @property
    def deferrals(self) -> dict[str, int]:
        """Times each child was deferred in this run."""
        return dict(self._deferrals)

    @property
    def attempts(self) -> dict[str, int]:
        """Attempts spent per child in this run (deferred and interrupted ones are not spent)."""
        return dict(self._attempts)

    @property
    def failures(self) -> dict[str, str]:
        """The reason of each child's last failure in this run."""
        return dict(self._failures)

    @property
    def retry_at(self) -> dict[str, float]:
        """Failed children and the ``clock`` time of their retry (sooner if the world changes)."""
        return {n: t for n, t in self._held.items() if t is not None}

    @property
    def running(self) -> tuple[str, ...]:
        """The names of the running children (at most ``max_concurrent``), in the order they started."""
        return tuple(c.name for c in self._active)

    @property
    def history(self) -> tuple[Attempt, ...]:
        """Every attempt of this run that ended, in the order they ended."""
        return tuple(self._history)

    def _reset_records(self) -> None:
        self._done: list[str] = []
        self._done_set: set[str] = set()
        self._skipped: set[str] = set()
        self._held: dict[str, float | None] = {}  # held-back children: retry time, None for a wait
        self._reasons: dict[str, str] = {}
        self._deferrals: dict[str, int] = {}
        self._attempts: dict[str, int] = {}
        self._failures: dict[str, str] = {}
        self._active: list[py_trees.behaviour.Behaviour] = []
        self._started: dict[str, tuple[int, float]] = {}
        self._failed_at: dict[str, int] = {}  # child -> the tick of its last failure or deferral
        self._history: list[Attempt] = []
        self._postconditions: dict[str, bool] = {}
        self._tick = 0
        self._first_read = True
        self._warned: set[str] = set()
        self._waits_changed = True  # skipped, deferred, deferrals, failures, retry_at: published when changed

    def _publish(self) -> None:
        bb = self._blackboard  # attribute writes: py_trees' access checks without set()'s key parsing
        bb.done = list(self._done)
        bb.attempts = dict(self._attempts)
        bb.running = [c.name for c in self._active]
        bb.history = tuple(self._history)
        if self._waits_changed:
            self._waits_changed = False
            bb.skipped = list(self.skipped)
            bb.deferred = self.deferred
            bb.deferrals = dict(self._deferrals)
            bb.failures = dict(self._failures)
            bb.retry_at = self.retry_at
