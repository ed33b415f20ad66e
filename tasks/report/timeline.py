"""What the subtask selector did, tick by tick, read from tick log records (live or from a file).

A :class:`Timeline` is fed :func:`bt_nodes.ticklog.snapshot` records in tick order, either as the tree
runs (``run_mission(on_record=timeline.add)``) or from a tick log (:meth:`Timeline.from_records`), so the
captions of a recording and the report page of a logged run say the same thing. From the selector's
records (``data.Subtasks``: done, deferred, attempts, failures, running) it derives

* :attr:`Timeline.events`: ``cereal_bars started (right arm)``, ``cereal_bars deferred: not visible``,
  ``soy_milk done (right arm)``, ``rusk failed: slipped``, and the selector's last word;
* :attr:`Timeline.spans`: one bar per attempt, with its arm(s), start, end, outcome and reason.

Times are the records' ``sim_time`` (simulated seconds from the start of the mission); a log without it
is timed in ticks. Arms are read from the acquire-arm behaviours' messages (``soy_milk uses the right
arm``).
"""

from __future__ import annotations

import dataclasses
import re
import typing

Record = dict[str, typing.Any]

_ARM = re.compile(r"\buses the (\S+) arm\b")


@dataclasses.dataclass(frozen=True)
class Event:
    """Something the selector did.

    Attributes:
        tick: the tick it happened in.
        time: its simulated time (s), or the tick for a log without times.
        subtask: the subtask (empty for the selector's last word).
        kind: ``started``, ``done``, ``deferred`` (a wait: retried when the world changes, no attempt
            spent), ``failed`` (an attempt spent), ``interrupted`` (halted) or ``finished`` (the selector ended).
        arms: the arm(s) the subtask held, ``"right"``, ``"left+right"`` or ``""``.
        reason: why it failed, or the selector's last message.
    """

    tick: int
    time: float
    subtask: str
    kind: str
    arms: str = ""
    reason: str = ""

    def __str__(self) -> str:
        arm = f" ({self.arms} arm)" if self.arms else ""
        if self.kind == "finished":
            return self.reason
        if self.kind in ("deferred", "failed"):
            return f"{self.subtask} {self.kind}: {self.reason}" if self.reason else f"{self.subtask} {self.kind}"
        return f"{self.subtask} {self.kind}{arm}"


@dataclasses.dataclass(frozen=True)
class Span:
    """One attempt at a subtask: a bar of the timeline.

    Attributes:
        subtask: its name.
        attempt: 1 for the first attempt.
        arms: the arm(s) it held (``""`` when it never got one).
        start, end: simulated times (s); ``end`` is None while it runs.
        start_tick, end_tick: the ticks it started and ended in.
        outcome: ``success``, ``failure`` or ``running``.
        reason: why it failed.
    """

    subtask: str
    attempt: int
    arms: str
    start: float
    end: float | None
    start_tick: int
    end_tick: int | None
    outcome: str
    reason: str = ""


def selector_node(record: Record) -> tuple[str, Record] | None:
    """The id and node of the (first) AdmissibleSubtaskSelector in a record, or None."""
    for i, node in record["behaviours"].items():
        if node.get("data", {}).get("Subtasks") is not None:
            return i, node
    return None


def _tries(state: dict[str, typing.Any], name: str) -> int:
    """How often the selector started ``name``: attempts spent or running, and deferrals (which spend none)."""
    return state["attempts"].get(name, 0) + state.get("deferrals", {}).get(name, 0)


def _arms(record: Record, top: str) -> str:
    """The arms named by acquire-arm messages below behaviour ``top`` (sorted, ``+``-joined)."""
    behaviours, found, stack = record["behaviours"], set(), [top]
    while stack:
        node = behaviours[stack.pop()]
        if node["status"] != "INVALID" and (m := _ARM.search(node.get("message", ""))):
            found.add(m.group(1))
        stack.extend(node.get("children", ()))
    return "+".join(sorted(found))


class Timeline:
    """Events and attempt spans of one selector, built record by record (see the module documentation)."""

    def __init__(self) -> None:
        self.events: list[Event] = []
        self.spans: list[Span] = []
        self.unit = "s"
        self.time = 0.0
        self.tick = -1
        self._open: dict[str, Span] = {}
        self._state: dict[str, typing.Any] = {"done": [], "deferred": {}, "deferrals": {}, "attempts": {}, "failures": {}, "running": []}
        self._status = "INVALID"

    @classmethod
    def from_records(cls, records: typing.Iterable[Record]) -> "Timeline":
        """The timeline of a whole tick log."""
        timeline = cls()
        for record in records:
            timeline.add(record)
        return timeline

    @property
    def running(self) -> list[tuple[str, str]]:
        """(subtask, arms) of the attempts running now."""
        return [(s.subtask, s.arms) for s in self._open.values()]

    @property
    def latest(self) -> Event | None:
        """The last event other than a start: what the selector last learnt (a start when nothing else happened)."""
        return next((e for e in reversed(self.events) if e.kind != "started"), self.events[-1] if self.events else None)

    def caption(self, now: float | None = None) -> list[str]:
        """Two lines for a frame: the time (``now``, default the last record's) and what runs on which arm;
        the selector's latest event, with its time."""
        running = ", ".join(f"{s} ({a or 'no'} arm)" for s, a in self.running) or "nothing running"
        latest = self.latest
        when = f"{latest.time:.1f} s: " if latest and self.unit == "s" else ""
        now = self.time if now is None else now
        return [f"{now:5.1f} s  {running}" if self.unit == "s" else f"tick {self.tick}  {running}",
                f"{when}{latest}" if latest else "the selector has not chosen yet"]

    def add(self, record: Record) -> None:
        """Take the next record (ticks must increase)."""
        self.tick = record["tick"]
        if "sim_time" in record:
            self.time = float(record["sim_time"])
        else:
            self.unit, self.time = "tick", float(self.tick)
        found = selector_node(record)
        if found is None:
            return
        sid, node = found
        state = node["data"]["Subtasks"]
        behaviours = record["behaviours"]
        child_ids = {behaviours[c]["name"]: c for c in node.get("children", ())}
        before, self._state = self._state, state
        running = set(state["running"])
        names = [behaviours[c]["name"] for c in node.get("children", ())]
        started = {n: max(0, _tries(state, n) - _tries(before, n)) for n in names}
        for name in names:  # ends first: a tick that ends one attempt and starts the next tells it in that order
            if name in self._open:
                if not self._open[name].arms:
                    self._open[name] = dataclasses.replace(self._open[name], arms=_arms(record, child_ids[name]))
                if started[name] or name not in running:
                    self._close(name, state, before)
        for name in names:
            for k in range(started[name]):
                attempt = _tries(state, name) - started[name] + k + 1
                span = Span(name, attempt, _arms(record, child_ids[name]), self.time, None, self.tick, None, "running")
                self._open[name] = span
                self.events.append(Event(self.tick, self.time, name, "started", span.arms))
                if k < started[name] - 1 or name not in running:
                    self._close(name, state, before)
        status = node["status"]
        if status in ("SUCCESS", "FAILURE") and status != self._status:
            self.events.append(Event(self.tick, self.time, "", "finished", reason=node.get("message", "")))
        self._status = status

    def _close(self, name: str, state: dict[str, typing.Any], before: dict[str, typing.Any]) -> None:
        span = self._open.pop(name)
        if name in state["done"] and name not in before["done"]:
            kind, outcome, reason = "done", "success", ""
        elif state.get("deferrals", {}).get(name, 0) > before.get("deferrals", {}).get(name, 0):
            kind, outcome, reason = "deferred", "failure", state["deferred"].get(name, "")  # a wait: no attempt spent
        elif "deferrals" not in state and name in state["deferred"] and state["attempts"].get(name, 0) < state.get("retries", 1 << 30):
            kind, outcome, reason = "deferred", "failure", state["deferred"][name]  # a log of the selector before deferrals
        elif state["failures"].get(name) and (state["attempts"].get(name, 0) > before["attempts"].get(name, 0) - (name in before["running"])
                                              or state["failures"].get(name) != before["failures"].get(name)):
            kind, outcome, reason = "failed", "failure", state["failures"][name]
        else:
            kind, outcome, reason = "interrupted", "failure", "interrupted"
        self.spans.append(dataclasses.replace(span, end=self.time, end_tick=self.tick, outcome=outcome, reason=reason))
        self.events.append(Event(self.tick, self.time, name, kind, span.arms, reason))

    def all_spans(self) -> list[Span]:
        """Every attempt in the order they started, those still running included (``outcome`` running)."""
        return sorted([*self.spans, *self._open.values()], key=lambda s: (s.start_tick, s.subtask))
