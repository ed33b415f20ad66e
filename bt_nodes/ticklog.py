"""The JSON-lines tick log: one snapshot of the whole tree per tick, written by a py_trees visitor.

Each line is one record in py_trees_js' snapshot shape, plus the tick number::

    {"tick": 3, "timestamp": 1765540000.1, "changed": true, "root": "<id>", "tip": "<id>",
     "visited_path": ["<id>", ...],
     "behaviours": {"<id>": {"id": "<id>", "name": "soy_milk", "status": "RUNNING",
                             "message": "soy_milk running", "colour": "#FFA500",
                             "children": ["<id>", ...],
                             "data": {"Type": "bt_nodes.subtask.Thread", "Kind": "sequence",
                                      "Feedback": "...", "Memory": true}}}}

Ids are the behaviours' uuids as strings; ``message`` (also ``data.Feedback``, where py_trees_js shows
it) is the feedback message; ``visited_path`` lists the behaviours ticked in that tick; a visitor given a
``clock`` adds ``sim_time`` (the clock's reading when the tick ended, e.g. simulated seconds); ``Kind`` is one
of admissible, selector, sequence, parallel, decorator, behaviour. An
:class:`~bt_nodes.AdmissibleSubtaskSelector` (Kind ``admissible``) adds ``data.Subtasks``: its records
(done, skipped, deferred, deferrals, attempts, failures, retry_at, running), ``retries``,
``max_deferrals`` and ``precedence``, the precedence between its children as ``[before, after]`` name
pairs. Logs written before the composite had its own kind say ``selector``; they replay as before.

Usage with a py_trees tree::

    tree = py_trees.trees.BehaviourTree(root)
    with TickLogVisitor("run.jsonl") as log:
        tree.add_visitor(log)
        tree.tick_tock(period_ms=0, number_of_iterations=100)
"""

from __future__ import annotations

import contextlib
import functools
import io
import json
import os
import pathlib
import time
import typing

import py_trees
from py_trees.common import Status

from bt_nodes.selector import AdmissibleSubtaskSelector
from ttm.errors import InputError
from ttm.files import at, name as checked_name, parse_json, read_text, shown

COLOURS = {
    "admissible": "#DDA0DD",
    "selector": "#00FFFF",
    "sequence": "#FFA500",
    "parallel": "#FFFF00",
    "decorator": "#DDDDDD",
    "behaviour": "#555555",
}
"""py_trees_js' node colours, by kind (plum for the admissible-subtask composite, which py_trees_js does not know)."""


def kind(behaviour: py_trees.behaviour.Behaviour) -> str:
    """admissible, selector, sequence, parallel, decorator or behaviour: what the views draw it as."""
    return _kind_of(type(behaviour))


@functools.cache
def _kind_of(cls: type) -> str:
    """:func:`kind` per class: py_trees' behaviours are ABCs, whose isinstance checks a tick log would pay
    for every node of every tick."""
    for base, name in (
        (AdmissibleSubtaskSelector, "admissible"),
        (py_trees.composites.Selector, "selector"),
        (py_trees.composites.Sequence, "sequence"),
        (py_trees.composites.Parallel, "parallel"),
        (py_trees.decorators.Decorator, "decorator"),
    ):
        if issubclass(cls, base):
            return name
    return "behaviour"


def _node(b: py_trees.behaviour.Behaviour, ids: dict[int, str]) -> dict[str, typing.Any]:
    """The snapshot record of ``b``; ``ids`` maps ``id(behaviour)`` to its uuid string, for ``b`` and its children."""
    k = kind(b)
    data: dict[str, typing.Any] = {
        "Type": py_trees.utilities.get_fully_qualified_name(b),
        "Kind": k,
        "Feedback": b.feedback_message,
    }
    if k in ("selector", "sequence"):
        data["Memory"] = bool(getattr(b, "memory", False))
    if k == "parallel":
        data["Policy"] = type(b.policy).__name__
        data["Synchronise"] = bool(b.policy.synchronise)
    if k == "admissible":
        data["Subtasks"] = {
            "done": list(b.done),
            "skipped": list(b.skipped),
            "deferred": b.deferred,
            "deferrals": b.deferrals,
            "attempts": b.attempts,
            "failures": b.failures,
            "retry_at": b.retry_at,
            "running": b.running,
            "retries": b.retries,
            "max_deferrals": b.max_deferrals,
            "precedence": [list(e) for e in b.precedence()],
        }
    node: dict[str, typing.Any] = {
        "id": ids[id(b)],
        "name": b.name,
        "status": b.status.value,
        "message": b.feedback_message,
        "colour": COLOURS[k],
        "data": data,
    }
    if b.children:
        node["children"] = [ids[id(c)] for c in b.children]
    return node


def snapshot(
    root: py_trees.behaviour.Behaviour,
    visited: typing.Iterable[py_trees.behaviour.Behaviour] = (),
    tick: int = 0,
    previous: dict[str, typing.Any] | None = None,
) -> dict[str, typing.Any]:
    """A py_trees_js snapshot of the tree under ``root`` (see the module documentation).

    Args:
        root: the root of the tree.
        visited: the behaviours ticked in this tick, in the order they were visited.
        tick: the tick number.
        previous: the previous tick's snapshot, to set ``changed``.
    """
    tree = list(root.iterate())
    ids = {id(b): str(b.id) for b in tree}  # a uuid is formatted anew by every str(): once per behaviour
    behaviours = {ids[id(b)]: _node(b, ids) for b in tree}
    tip = root.tip()

    def uid(b: py_trees.behaviour.Behaviour) -> str:
        return ids.get(id(b)) or str(b.id)

    visited_path = list(dict.fromkeys(map(uid, visited)))
    changed = previous is None or visited_path != previous["visited_path"] or any(
        previous["behaviours"].get(i, {}).get("status") != n["status"] for i, n in behaviours.items()
    )
    return {
        "tick": tick,
        "timestamp": time.time(),
        "changed": changed,
        "root": ids[id(root)],
        "tip": uid(tip) if tip is not None else None,
        "visited_path": visited_path,
        "behaviours": behaviours,
    }


class TickLogVisitor(py_trees.visitors.VisitorBase):
    """Writes one :func:`snapshot` per tick as a JSON line (add it to a py_trees BehaviourTree).

    The visitor sees the behaviours ticked in a tick (the root last) and writes the record when the
    tick is finalised; ticks are numbered from 0. The file is flushed after every record, so a crash
    loses at most the tick in progress.

    Args:
        target: a path (created or truncated), an open text stream, or None to write nothing.
        clock: read at the end of every tick for the record's ``sim_time`` (e.g. the simulation's time).
        on_record: called with every record as it is written (a live view of the run).
    """

    def __init__(
        self,
        target: str | os.PathLike | typing.TextIO | None,
        clock: typing.Callable[[], float] | None = None,
        on_record: typing.Callable[[dict[str, typing.Any]], None] | None = None,
    ):
        super().__init__(full=False)
        self._stream: typing.TextIO | None
        if isinstance(target, (str, os.PathLike)):
            self._stream = open(target, "w", encoding="utf-8")
            self._owned = True
        else:
            self._stream, self._owned = target, False
        self.clock, self.on_record = clock, on_record
        self.tick = 0
        self._visited: list[py_trees.behaviour.Behaviour] = []
        self._previous: dict[str, typing.Any] | None = None

    def initialise(self) -> None:
        """Start a tick."""
        self._visited = []

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        """Note a ticked behaviour."""
        self._visited.append(behaviour)

    def finalise(self) -> None:
        """Write the tick's record (nothing if nothing was ticked)."""
        if not self._visited:
            return
        record = snapshot(self._visited[-1], self._visited, self.tick, self._previous)
        if self.clock is not None:
            record["sim_time"] = round(float(self.clock()), 6)
        if self._stream is not None:
            with self._named_errors():
                self._stream.write(json.dumps(record, separators=(",", ":")) + "\n")
                self._stream.flush()
        if self.on_record is not None:
            self.on_record(record)
        self._previous = record
        self.tick += 1

    def close(self) -> None:
        """Close the file (a stream passed in is left open)."""
        if self._owned and self._stream is not None:
            with self._named_errors():
                self._stream.close()

    @contextlib.contextmanager
    def _named_errors(self) -> typing.Iterator[None]:
        """Name the log in a write error (a full disk): the command reports it in one line."""
        try:
            yield
        except OSError as e:
            raise OSError(e.errno, e.strerror, getattr(self._stream, "name", "the tick log")) from None

    def __enter__(self) -> "TickLogVisitor":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


_SUBTASK_RECORDS = (("done", list), ("deferred", dict), ("attempts", dict), ("failures", dict), ("retries", int), ("precedence", list))
_NEWER_RECORDS = (("skipped", list), ("deferrals", dict), ("retry_at", dict), ("max_deferrals", int))  # optional: older logs lack them


def _check_node(i: str, node: typing.Any, behaviours: dict[str, typing.Any], where: str) -> None:
    what = f"{where}: behaviour {shown(i)}"
    if not isinstance(node, dict) or not all(k in node for k in ("id", "name", "status")):
        raise InputError(f"{what} needs 'id', 'name' and 'status'")
    with at(what):
        checked_name(node["name"], "'name'", spaces=True)  # no control characters: they would forge lines
    if not isinstance(node.get("message", ""), str):
        raise InputError(f"{what}: 'message' must be a string")
    if not isinstance(node["status"], str) or node["status"] not in {s.value for s in Status}:
        raise InputError(f"{what} has an unknown status {shown(node['status'])}")
    children = node.get("children", [])
    if not isinstance(children, list) or not all(isinstance(c, str) for c in children):
        raise InputError(f"{what}: 'children' must be a list of behaviour ids")
    for child in children:
        if child not in behaviours:
            raise InputError(f"{what} has an unknown child {shown(child)}")
    data = node.get("data", {})
    if not isinstance(data, dict) or not isinstance(data.get("Feedback", ""), str):
        raise InputError(f"{what}: 'data' must be an object (with a string 'Feedback')")
    state = data.get("Subtasks")
    if state is not None:
        if not isinstance(state, dict) or not all(isinstance(state.get(k), t) for k, t in _SUBTASK_RECORDS):
            raise InputError(f"{what}: 'data.Subtasks' needs {', '.join(k for k, _ in _SUBTASK_RECORDS)}")
        for k, t in _NEWER_RECORDS:
            if k in state and not isinstance(state[k], t):
                raise InputError(f"{what}: 'data.Subtasks.{k}' must be a {t.__name__}")
        if not all(isinstance(e, list) and len(e) == 2 for e in state["precedence"]):
            raise InputError(f"{what}: 'data.Subtasks.precedence' must be [before, after] pairs")


def _check_record(record: typing.Any, where: str) -> dict[str, typing.Any]:
    if not isinstance(record, dict):
        raise InputError(f"{where}: expected a JSON object, got {type(record).__name__}")
    for key, types in (("tick", int), ("root", str), ("behaviours", dict), ("visited_path", list)):
        if not isinstance(record.get(key), types) or isinstance(record.get(key), bool):
            raise InputError(f"{where}: missing or invalid {key!r} (not a tick log record)")
    if "sim_time" in record and (not isinstance(record["sim_time"], (int, float)) or isinstance(record["sim_time"], bool)):
        raise InputError(f"{where}: 'sim_time' must be a number")
    if not isinstance(record.get("tip"), (str, type(None))):
        raise InputError(f"{where}: 'tip' must be a behaviour id or null")
    behaviours = record["behaviours"]
    for i, node in behaviours.items():
        _check_node(i, node, behaviours, where)
    if record["root"] not in behaviours:
        raise InputError(f"{where}: the root {record['root']!r} is not among the behaviours")
    seen, stack = set(), [record["root"]]
    while stack:  # a tree: every behaviour below the root once (no cycle, no shared child)
        i = stack.pop()
        if i in seen:
            raise InputError(f"{where}: behaviour {i!r} appears twice in the tree (not a tree)")
        seen.add(i)
        stack.extend(behaviours[i].get("children", ()))
    return record


def read_tick_log(path: str | os.PathLike) -> list[dict[str, typing.Any]]:
    """Every record of a tick log, validated.

    Raises:
        InputError: naming the file and line of a missing, empty or malformed log.
    """
    p = pathlib.Path(path)
    text = read_text(p, "the tick log")
    records = []
    for n, line in enumerate(io.StringIO(text), start=1):
        if not line.strip():
            continue
        record = parse_json(line, f"{p}: line {n}")
        records.append(_check_record(record, f"{p}: line {n}"))
    if not records:
        raise InputError(f"{p}: empty tick log")
    return records


def record_at(records: typing.Sequence[dict[str, typing.Any]], tick: int | None, source: str = "log") -> dict[str, typing.Any]:
    """The record of ``tick`` (the last one when None).

    Raises:
        InputError: when the log has no such tick, naming the ticks it has.
    """
    if tick is None:
        return records[-1]
    for r in records:
        if r["tick"] == tick:
            return r
    raise InputError(f"{source}: no tick {tick} (ticks {records[0]['tick']}..{records[-1]['tick']})")
