"""The task specification: :class:`TaskSpec` and its parts, read from ``ttm-task-spec/1`` JSON and checked
on construction (every subtask's relations realisable, a hand assignment admissible, the precedence acyclic).
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass
from typing import Any, Sequence

import networkx as nx

from ttm.allen import DEFAULT_MARGIN, Relation, parse_relation
from ttm.action import action_name
from ttm.demonstration import MAX_TIME
from ttm.errors import SpecError
from ttm.files import array, at, fields, name as checked_name, number, read_json, shown
from ttm.structure import FixedRelation
from ttm.synthetic.network import _duration_variants, _network, _precedence_graph, _threads
from ttm.synthetic.orders import hand_assignments


SPEC_FORMAT = "ttm-task-spec/1"
SPEC_KEYS = frozenset({"format", "name", "hands", "pause", "clearance", "sync", "margin", "subtasks", "precedence"})


@dataclass(frozen=True)
class TimeSpec:
    """A duration or pause in seconds: a continuous range ``[low, high]``, or discrete ``choices``.

    JSON: ``[low, high]`` or ``{"choices": [2, 3, 4]}``.

    Attributes:
        low: the least time (with choices, the least choice).
        high: the largest time (with choices, the largest choice).
        choices: the discrete times, each a variant of its own; empty for a continuous range.
    """

    low: float
    high: float
    choices: tuple[float, ...] = ()

    @property
    def bounds(self) -> tuple[float, float]:
        """``(least, largest)`` time."""
        return (min(self.choices), max(self.choices)) if self.choices else (self.low, self.high)

    def to_json(self) -> Any:
        return {"choices": list(self.choices)} if self.choices else [self.low, self.high]

    @classmethod
    def from_json(cls, value: Any, where: str) -> "TimeSpec":
        """Parse ``[low, high]`` or ``{"choices": [...]}``.

        Raises:
            SpecError: for anything else, or times that are not finite, positive and ordered.
        """
        if isinstance(value, dict) and set(value) == {"choices"} and isinstance(value["choices"], list):
            nums = _times(value["choices"], where)
            if not nums:
                raise SpecError(f"{where}: 'choices' is empty")
            if len(set(nums)) != len(nums):  # a repeat would count (and generate) the same variant twice
                raise SpecError(f"{where}: 'choices' repeats a value: {value['choices']}")
            return cls(min(nums), max(nums), tuple(nums))
        if isinstance(value, list) and len(value) == 2:
            low, high = _times(value, where)
            if high < low:
                raise SpecError(f"{where}: range [{low}, {high}] ends before it starts")
            return cls(low, high)
        raise SpecError(f"{where}: expected [low, high] or {{\"choices\": [...]}}, got {shown(value)}")


def _times(values: list, where: str) -> list[float]:
    with at(where, SpecError):
        return [float(number(v, "a time", 0, MAX_TIME)) for v in values]


@dataclass(frozen=True)
class ActionSpec:
    """One action of a subtask: ``verb object``, the hands that may do it and its duration."""

    verb: str
    object: str | None
    hands: tuple[str, ...]
    duration: TimeSpec

    @property
    def name(self) -> str:
        return action_name(self.verb, self.object)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"verb": self.verb}
        if self.object:
            d["object"] = self.object
        d.update(hands=list(self.hands), duration=self.duration.to_json())
        return d


@dataclass(frozen=True)
class SubtaskSpec:
    """A subtask of a spec: its actions and the relations between them.

    Attributes:
        name: unique among the task's subtasks.
        actions: in the order their times are sampled.
        constraints: ``source relation target`` between two of its actions, any Allen relation (the same
            type as the relations of an inferred :class:`~ttm.structure.Subtask`).
    """

    name: str
    actions: tuple[ActionSpec, ...]
    constraints: tuple[FixedRelation, ...] = ()

    def action(self, name: str) -> ActionSpec:
        """The action called ``name``.

        Raises:
            KeyError: when the subtask has none.
        """
        return _named(self.actions, name, f"subtask {self.name!r} has no action")

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "actions": [a.to_dict() for a in self.actions],
            "constraints": [c.to_dict() for c in self.constraints],
        }


@dataclass(frozen=True)
class TaskSpec:
    """A task to generate demonstrations of.

    Attributes:
        name: names the generated demonstrations (``name_000``, ...).
        hands: the tracks of a demonstration.
        subtasks: performed one at a time, in an order the precedence admits.
        precedence: ``(a, b)`` subtask names: a is done before b.
        pause: between consecutive subtasks.
        clearance: least distance (s) realising a strict point relation; above ``margin``.
        sync: largest distance (s) realising a "when" point relation (the gap of ``meets``); below ``margin``.
        margin: the soft Allen margin the generated relations are checked with.
    """

    name: str
    hands: tuple[str, ...]
    subtasks: tuple[SubtaskSpec, ...]
    precedence: tuple[tuple[str, str], ...] = ()
    pause: TimeSpec = TimeSpec(0.5, 2.0)
    clearance: float = 0.5
    sync: float = 0.15
    margin: float = DEFAULT_MARGIN

    def __post_init__(self) -> None:
        _validate(self)

    def subtask(self, name: str) -> SubtaskSpec:
        """The subtask called ``name``.

        Raises:
            KeyError: when the task has none.
        """
        return _named(self.subtasks, name, f"task {self.name!r} has no subtask")

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": SPEC_FORMAT,
            "name": self.name,
            "hands": list(self.hands),
            "pause": self.pause.to_json(),
            "clearance": self.clearance,
            "sync": self.sync,
            "margin": self.margin,
            "subtasks": [s.to_dict() for s in self.subtasks],
            "precedence": [{"from": a, "relation": "before", "to": b} for a, b in self.precedence],
        }

    @classmethod
    def from_dict(cls, d: Any, file: str | None = None) -> "TaskSpec":
        """Parse a ``ttm-task-spec/1`` document.

        Raises:
            SpecError: naming the file and the item at fault.
        """
        where = file or "task spec"
        try:
            return _parse_spec(d)
        except SpecError as e:
            raise SpecError(str(e) if str(e).startswith(where) else f"{where}: {e}") from None
        except (KeyError, TypeError, AttributeError, ValueError) as e:
            raise SpecError(f"{where}: malformed spec: {e!r}") from None


def _named(items: Sequence[Any], name: str, missing: str) -> Any:
    """The item of ``items`` whose ``.name`` is ``name``; else KeyError: ``missing 'name' (have ...)``."""
    for x in items:
        if x.name == name:
            return x
    raise KeyError(f"{missing} {name!r} (have {', '.join(x.name for x in items)})")


def _parse_spec(d: Any) -> TaskSpec:
    if not isinstance(d, dict) or d.get("format") != SPEC_FORMAT:
        got = d.get("format") if isinstance(d, dict) else type(d).__name__
        raise SpecError(f"not a {SPEC_FORMAT} document (format: {shown(got)})")
    with at("spec", SpecError):  # a misspelt "precedence" would otherwise give a task without any order
        fields(d, ("format", "name", "subtasks"), sorted(SPEC_KEYS - {"format", "name", "subtasks"}))
    with at("spec", SpecError):
        hands = _names(d.get("hands", ["left", "right"]))
    with at("spec", SpecError):
        subtasks = array(d["subtasks"], "'subtasks'")
    subtasks = [_parse_subtask(s, i, hands) for i, s in enumerate(subtasks)]
    precedence = []
    with at("spec", SpecError):
        array(d.get("precedence", []), "'precedence'")
    for j, p in enumerate(d.get("precedence", [])):
        pw = f"precedence {j}"
        with at(pw, SpecError):
            fields(p, ("from", "to"), ("relation",))
            source, target = (checked_name(p[key], repr(key)) for key in ("from", "to"))
        rel = _relation(p.get("relation", "before"), pw)
        if rel is not Relation.BEFORE:
            raise SpecError(f"{pw}: subtasks are related by 'before' only, got {rel.value!r}")
        precedence.append((source, target))
    kwargs: dict[str, Any] = {k: _times([d[k]], k)[0] for k in ("clearance", "sync", "margin") if k in d}
    if "pause" in d:
        kwargs["pause"] = TimeSpec.from_json(d["pause"], "pause")
    with at("spec", SpecError):
        name = checked_name(d["name"], "'name'")
    spec = TaskSpec(name, hands, tuple(subtasks), tuple(precedence), **kwargs)
    actions = [a for sub in spec.subtasks for a in sub.actions]
    longest = sum(a.duration.bounds[1] + spec.clearance for a in actions) + len(spec.subtasks) * spec.pause.bounds[1]
    if longest > MAX_TIME:  # generated segments must stay within the times a demonstration may have
        raise SpecError(f"spec: a demonstration could last {longest:g} s, beyond the {MAX_TIME:g} s segments may reach")
    return spec


def _parse_subtask(s: Any, i: int, hands: tuple[str, ...]) -> SubtaskSpec:
    with at(f"subtask {i}", SpecError):
        fields(s, ("name", "actions"), ("constraints",))
        name = checked_name(s["name"], "'name'")
    where = f"subtask {name!r}"
    actions = []
    with at(where, SpecError):
        array(s["actions"], "'actions'")
        array(s.get("constraints", []), "'constraints'")
    for j, a in enumerate(s["actions"]):
        with at(f"{where}, action {j}", SpecError):
            fields(a, ("verb", "duration"), ("object", "hands"))
            obj = a.get("object")
            verb, obj = checked_name(a["verb"], "'verb'"), None if obj is None else checked_name(obj, "'object'")
            action_hands = _names(a.get("hands", list(hands)))
        actions.append(ActionSpec(verb, obj, action_hands, TimeSpec.from_json(a["duration"], f"{where}, action {j}")))
    constraints = []
    for j, c in enumerate(s.get("constraints", [])):
        cw = f"{where}, constraint {j}"
        with at(cw, SpecError):
            fields(c, ("from", "relation", "to"))
            source, target = (checked_name(c[key], repr(key), spaces=True) for key in ("from", "to"))
        constraints.append(FixedRelation(source, _relation(c["relation"], cw), target))
    return SubtaskSpec(name, tuple(actions), tuple(constraints))


def _relation(value: Any, where: str) -> Relation:
    if not isinstance(value, str):
        raise SpecError(f"{where}: the relation must be a name, got {shown(value)}")
    try:
        return parse_relation(value)
    except ValueError as e:
        raise SpecError(f"{where}: {e}") from None


def _names(value: Any) -> tuple[str, ...]:
    return tuple(checked_name(v, "a hand") for v in array(value, "'hands'"))


def load_spec(path: str | pathlib.Path) -> TaskSpec:
    """Read a ``ttm-task-spec/1`` JSON file.

    Raises:
        SpecError: for an unreadable file, malformed JSON or an invalid spec.
    """
    return TaskSpec.from_dict(read_json(path, "task spec", SpecError), str(path))



def _validate(spec: TaskSpec) -> None:
    if not spec.hands or len(set(spec.hands)) != len(spec.hands):
        raise SpecError(f"hands must be distinct names, got {list(spec.hands)}")
    if not spec.subtasks:
        raise SpecError("a task needs at least one subtask")
    if not 0 <= spec.sync < spec.margin < spec.clearance:
        raise SpecError(
            f"need 0 <= sync < margin < clearance for relations to be recognisable, got sync {spec.sync}, "
            f"margin {spec.margin}, clearance {spec.clearance}"
        )
    names = [s.name for s in spec.subtasks]
    if len(set(names)) != len(names):
        raise SpecError(f"duplicate subtask names: {sorted(n for n in set(names) if names.count(n) > 1)}")
    for s in spec.subtasks:
        _validate_subtask(spec, s)
    for a, b in spec.precedence:
        for x in (a, b):
            if x not in names:
                raise SpecError(f"precedence {a!r} before {b!r}: no subtask {x!r} (have {', '.join(names)})")
    g = _precedence_graph(spec)
    if not nx.is_directed_acyclic_graph(g):
        cycle = [a for a, _ in nx.find_cycle(g)]
        raise SpecError(f"cyclic precedence between subtasks: {' -> '.join(cycle + cycle[:1])}")


def _validate_subtask(spec: TaskSpec, s: SubtaskSpec) -> None:
    where = f"subtask {s.name!r}"
    if not s.actions:
        raise SpecError(f"{where}: no actions")
    names = [a.name for a in s.actions]
    if len(set(names)) != len(names):
        raise SpecError(f"{where}: an action occurs twice: {sorted(n for n in set(names) if names.count(n) > 1)}")
    for a in s.actions:
        allowed = [h for h in a.hands if h in spec.hands]
        if not allowed:
            raise SpecError(f"{where}, action {a.name!r}: no hand may do it (hands {list(a.hands)}, task hands {list(spec.hands)})")
        if a.duration.bounds[0] <= 0:
            raise SpecError(f"{where}, action {a.name!r}: durations must be > 0")
    for c in s.constraints:
        for x in (c.source, c.target):
            if x not in names:
                raise SpecError(f"{where}: constraint {c.source!r} {c.relation} {c.target!r}: no action {x!r} here")
        if c.source == c.target:
            raise SpecError(f"{where}: constraint relates {c.source!r} to itself")
    for thread in _threads(s):
        if not set.intersection(*(set(s.action(a).hands) & set(spec.hands) for a in thread)):
            raise SpecError(f"{where}: no hand may do the whole thread {' meets '.join(thread)}")
    for durations in _duration_variants(s):
        _network(spec, s, durations, where)
    if not hand_assignments(spec, s.name):
        raise SpecError(f"{where}: no admissible hand assignment (threads of one hand must be ordered by the constraints)")
