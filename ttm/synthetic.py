"""Synthetic demonstrations from a task specification (paper, Section V-A: "a generator ... takes as input a
set of actions, together with a set of temporal constraints between these actions, and outputs all possible
demonstrations, which are valid given the set of temporal constraints").

A :class:`TaskSpec` groups actions (verb, object, the hands that may do them, a duration) into subtasks,
relates actions of one subtask by any Allen relation, and orders subtasks by ``before``. A demonstration
performs the subtasks one after the other, in an order admitted by the precedence, with pauses between them;
within a subtask every action is placed so that each stated relation holds under the soft Allen relations of
:mod:`ttm.allen`.

Generation rules (what the paper leaves open):

- Actions chained by ``meets`` inside a subtask form an execution thread, done by one hand (the paper's
  threads: "sequences of actions, which were executed by one hand"). A hand assignment gives every thread
  one of the hands all its actions allow; it is admissible when every two threads of one hand are ordered
  by the constraints (so one hand never does two things at once).
- Relations are realised with a clearance: strict point relations ("before", "after") keep at least
  ``clearance`` seconds apart, "when" relations at most ``sync`` seconds apart (``meets`` leaves a gap of
  0..sync). With ``clearance`` above and ``sync`` below the margin, relate() recovers every stated relation.
- Timing is a simple temporal network per subtask (difference constraints between interval endpoints); it
  is checked by all-pairs shortest paths (a negative cycle means the relations cannot be realised) and
  sampled one endpoint at a time within the bounds the network still allows.
- Every valid demonstration: all admissible subtask orders x all admissible hand assignments x all
  combinations of discrete time choices (a duration or pause given as ``{"choices": [...]}``); continuous
  times (``[low, high]``) are sampled, seeded, for each of them.

The spec is JSON (``"format": "ttm-task-spec/1"``)::

    {"format": "ttm-task-spec/1", "name": "cleanup", "hands": ["left", "right"],
     "pause": [0.5, 2.0],
     "subtasks": [{"name": "soy_milk",
                   "actions": [{"verb": "lift", "object": "soy_milk", "hands": ["left", "right"],
                                "duration": [1, 3]}, ...],
                   "constraints": [{"from": "lift soy_milk", "relation": "meets", "to": "drop soy_milk"}]}],
     "precedence": [{"from": "soy_milk", "relation": "before", "to": "rusk"}]}
"""

from __future__ import annotations

import itertools
import json
import math
import pathlib
from dataclasses import dataclass
from typing import Any, Iterator, Mapping, Sequence

import networkx as nx
import numpy as np

from ttm.allen import DEFAULT_MARGIN, Relation, parse_relation, relate
from ttm.demonstration import MAX_TIME, Demonstration, Segment, action_name
from ttm.errors import InputError
from ttm.files import array, at, fields, name as checked_name, number, read_json, shown, write_atomic
from ttm.structure import FixedRelation, Subtask, TaskStructure, subtask_kind

SPEC_FORMAT = "ttm-task-spec/1"
SPEC_KEYS = frozenset({"format", "name", "hands", "pause", "clearance", "sync", "margin", "subtasks", "precedence"})


class SpecError(InputError):
    """An invalid task specification; the message names the file, the subtask and the item at fault."""


# --------------------------------------------------------------------------------------------------
# The specification
# --------------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------------
# Validation and the temporal network of a subtask
# --------------------------------------------------------------------------------------------------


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


def _precedence_graph(spec: TaskSpec) -> nx.DiGraph:
    g = nx.DiGraph()
    g.add_nodes_from(s.name for s in spec.subtasks)
    g.add_edges_from(spec.precedence)
    return g


def _threads(s: SubtaskSpec) -> list[tuple[str, ...]]:
    """Chains of ``meets``, each in time order (a lone action is a thread of its own)."""
    g = nx.DiGraph()
    g.add_nodes_from(a.name for a in s.actions)
    for c in s.constraints:
        if c.relation is Relation.MEETS:
            g.add_edge(c.source, c.target)
        elif c.relation is Relation.MET_BY:
            g.add_edge(c.target, c.source)
    order = {a.name: i for i, a in enumerate(s.actions)}
    threads = []
    for comp in nx.weakly_connected_components(g):
        sub = g.subgraph(comp)
        if not nx.is_directed_acyclic_graph(sub) or any(d > 1 for _, d in sub.in_degree) or any(d > 1 for _, d in sub.out_degree):
            raise SpecError(
                f"subtask {s.name!r}: the meets chain of {', '.join(sorted(comp, key=order.get))} branches or "
                f"closes a cycle; a thread is one hand's sequence of actions"
            )
        threads.append(tuple(nx.topological_sort(sub)))
    return sorted(threads, key=lambda t: order[t[0]])


def _duration_variants(s: SubtaskSpec) -> list[tuple[float | None, ...]]:
    """Every combination of the discrete duration choices (None for a continuous duration)."""
    return list(itertools.product(*[a.duration.choices or (None,) for a in s.actions]))


def _endpoint_constraints(rel: Relation, x: int, y: int, c: float, g: float) -> list[tuple[int, int, float, float]]:
    """``(i, j, lo, hi)`` meaning ``lo <= t_j - t_i <= hi`` for ``x rel y``; interval k spans (2k, 2k+1)."""
    if not rel.is_basic:
        return _endpoint_constraints(rel.inverse, y, x, c, g)
    xs, xe, ys, ye = 2 * x, 2 * x + 1, 2 * y, 2 * y + 1
    inf = math.inf
    return {
        Relation.BEFORE: [(xe, ys, c, inf)],
        Relation.MEETS: [(xe, ys, 0.0, g)],
        Relation.OVERLAPS: [(xs, ys, c, inf), (ys, xe, c, inf), (xe, ye, c, inf)],
        Relation.STARTS: [(xs, ys, -g, g), (xe, ye, c, inf)],
        Relation.FINISHES: [(ys, xs, c, inf), (xe, ye, -g, g)],
        Relation.DURING: [(ys, xs, c, inf), (xe, ye, c, inf)],
        Relation.EQUALS: [(xs, ys, -g, g), (xe, ye, -g, g)],
    }[rel]


def _network(spec: TaskSpec, s: SubtaskSpec, durations: Sequence[float | None], where: str) -> np.ndarray:
    """The minimal simple temporal network of a subtask: ``d[i, j]`` bounds ``t_j - t_i`` from above.

    Variables are the endpoints of the actions (2k, 2k+1) and the subtask's origin (last), every endpoint
    within ``[0, horizon]`` of it.

    Raises:
        SpecError: when the constraints cannot be realised together.
    """
    n = len(s.actions)
    origin = 2 * n
    d = np.full((2 * n + 1, 2 * n + 1), math.inf)
    np.fill_diagonal(d, 0.0)

    def bound(i: int, j: int, lo: float, hi: float) -> None:
        d[i, j] = min(d[i, j], hi)
        d[j, i] = min(d[j, i], -lo)

    horizon = sum(a.duration.bounds[1] + spec.clearance + spec.sync for a in s.actions)
    index = {a.name: k for k, a in enumerate(s.actions)}
    for k, (a, fixed) in enumerate(zip(s.actions, durations)):
        lo, hi = (fixed, fixed) if fixed is not None else a.duration.bounds
        bound(2 * k, 2 * k + 1, lo, hi)
        bound(origin, 2 * k, 0.0, horizon)
        bound(origin, 2 * k + 1, 0.0, horizon)
    for c in s.constraints:
        for i, j, lo, hi in _endpoint_constraints(c.relation, index[c.source], index[c.target], spec.clearance, spec.sync):
            bound(i, j, lo, hi)
    for k in range(d.shape[0]):  # Floyd-Warshall
        d = np.minimum(d, d[:, k, None] + d[None, k, :])
    if np.any(np.diag(d) < -1e-9):
        stated = "; ".join(f"{c.source} {c.relation} {c.target}" for c in s.constraints)
        fixed = {a.name: v for a, v in zip(s.actions, durations) if v is not None}
        raise SpecError(
            f"{where}: the relations cannot be realised together with the durations"
            f"{f' {fixed}' if fixed else ''} (clearance {spec.clearance} s): {stated}"
        )
    return d


# --------------------------------------------------------------------------------------------------
# Orders, hand assignments, timing
# --------------------------------------------------------------------------------------------------


def orderings(spec: TaskSpec) -> list[tuple[str, ...]]:
    """Every order of the subtasks that respects the precedence (sorted)."""
    return sorted(tuple(o) for o in nx.all_topological_sorts(_precedence_graph(spec)))


def hand_assignments(spec: TaskSpec, subtask: str) -> list[dict[str, str]]:
    """Every admissible assignment of hands to the actions of a subtask (action name -> hand).

    A thread (a ``meets`` chain) goes to one hand all its actions allow; two threads of one hand must be
    ordered by the constraints, whatever the discrete duration choices.

    Raises:
        KeyError: for a subtask the spec does not have.
    """
    s = spec.subtask(subtask)
    threads = _threads(s)
    index = {a.name: k for k, a in enumerate(s.actions)}
    networks = [_network(spec, s, durations, subtask) for durations in _duration_variants(s)]
    options = [sorted(set.intersection(*(set(s.action(a).hands) for a in t)) & set(spec.hands), key=spec.hands.index) for t in threads]

    def ordered(t1: tuple[str, ...], t2: tuple[str, ...]) -> bool:
        def before(a: str, b: str) -> bool:  # a ends no later than b starts in every solution
            return all(d[2 * index[b], 2 * index[a] + 1] <= 1e-9 for d in networks)

        return all(before(a, b) for a in t1 for b in t2) or all(before(b, a) for a in t1 for b in t2)

    result = []
    for choice in itertools.product(*options):
        if all(ordered(threads[i], threads[j]) for i, j in itertools.combinations(range(len(threads)), 2) if choice[i] == choice[j]):
            result.append({a: hand for t, hand in zip(threads, choice) for a in t})
    return result


def _sample_times(d: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Endpoint times from a minimal network, one variable at a time within the bounds still allowed."""
    d = d.copy()
    origin = d.shape[0] - 1
    times = np.zeros(d.shape[0])
    for v in range(origin):
        lo, hi = -d[v, origin], d[origin, v]
        t = float(rng.uniform(lo, hi)) if hi > lo else lo
        times[v] = t
        d[origin, v], d[v, origin] = min(d[origin, v], t), min(d[v, origin], -t)
        d = np.minimum(d, np.minimum(d[:, origin, None] + d[origin, v] + d[None, v, :], d[:, v, None] + d[v, origin] + d[None, origin, :]))
    return times


@dataclass(frozen=True)
class Variant:
    """One valid way to perform the task, up to the continuous times.

    Attributes:
        order: subtask names in execution order.
        hands: per subtask, action name -> hand.
        durations: per subtask, the discrete duration choice of each action (None: sampled).
        pauses: the discrete pause choice before each subtask but the first (None: sampled).
    """

    order: tuple[str, ...]
    hands: Mapping[str, Mapping[str, str]]
    durations: Mapping[str, tuple[float | None, ...]]
    pauses: tuple[float | None, ...]


def variants(spec: TaskSpec) -> Iterator[Variant]:
    """Every valid variant: orders x hand assignments x discrete time choices, in a fixed order."""
    names = [s.name for s in spec.subtasks]
    hands = [hand_assignments(spec, n) for n in names]
    durs = [_duration_variants(s) for s in spec.subtasks]
    pauses = list(itertools.product(*[spec.pause.choices or (None,)] * (len(names) - 1)))
    for order in orderings(spec):
        for h in itertools.product(*hands):
            for dv in itertools.product(*durs):
                for p in pauses:
                    yield Variant(order, dict(zip(names, h)), dict(zip(names, dv)), p)


def count_valid(spec: TaskSpec) -> int:
    """The size of the valid set: orders x hand assignments x discrete time choices."""
    per_subtask = [len(hand_assignments(spec, s.name)) * len(_duration_variants(s)) for s in spec.subtasks]
    pauses = len(spec.pause.choices or (None,)) ** (len(spec.subtasks) - 1)
    return len(orderings(spec)) * math.prod(per_subtask) * pauses


def random_variant(spec: TaskSpec, rng: np.random.Generator, order: Sequence[str] | None = None) -> Variant:
    """A uniformly drawn valid variant (with ``order`` given, one of that order).

    Raises:
        SpecError: for an order that is not one of the subtasks each once, or that the precedence does not
            admit.
    """
    admissible = orderings(spec)
    if order is None:
        order = admissible[int(rng.integers(len(admissible)))]
    elif sorted(order) != sorted(s.name for s in spec.subtasks):
        raise SpecError(f"order {' -> '.join(order)}: need each of the subtasks {', '.join(s.name for s in spec.subtasks)} once")
    elif tuple(order) not in admissible:
        raise SpecError(f"order {' -> '.join(order)} violates the precedence {spec.precedence}")
    hands, durs = {}, {}
    for s in spec.subtasks:
        options = hand_assignments(spec, s.name)
        hands[s.name] = options[int(rng.integers(len(options)))]
        durs[s.name] = tuple(float(rng.choice(a.duration.choices)) if a.duration.choices else None for a in s.actions)
    pauses = tuple(float(rng.choice(spec.pause.choices)) if spec.pause.choices else None for _ in order[1:])
    return Variant(tuple(order), hands, durs, pauses)


def demonstrate(spec: TaskSpec, variant: Variant, rng: np.random.Generator, name: str) -> Demonstration:
    """One demonstration of ``variant``, its continuous times drawn from ``rng`` (rounded to 1 ms).

    Raises:
        SpecError: when a stated relation is not recognised by relate() in the result (durations too short
            for the margin).
    """
    tracks: dict[str, list[Segment]] = {h: [] for h in spec.hands}
    cursor = 0.0
    for k, sname in enumerate(variant.order):
        s = spec.subtask(sname)
        if k:
            pause = variant.pauses[k - 1]
            cursor += pause if pause is not None else float(rng.uniform(*spec.pause.bounds))
        times = _sample_times(_network(spec, s, variant.durations[sname], sname), rng)[:-1]
        times = np.round(cursor + times - times.min(), 3)
        for k2, a in enumerate(s.actions):
            tracks[variant.hands[sname][a.name]].append(Segment(float(times[2 * k2]), float(times[2 * k2 + 1]), a.verb, a.object))
        cursor = float(times.max())
    demo = Demonstration(name=name, tracks={h: tuple(sorted(segs)) for h, segs in tracks.items()})
    bad = violations(spec, demo)
    if bad:
        raise SpecError(f"{name}: generated times do not show the stated relations at margin {spec.margin}: {bad[0]}")
    return demo


def violations(spec: TaskSpec, demo: Demonstration) -> list[str]:
    """The constraints of ``spec`` that ``demo`` breaks, as readable lines (empty when it is valid).

    Each subtask is assumed performed once: its window spans the actions only it has, and an action several
    subtasks share is taken as its occurrence overlapping that window most. Constraints are checked between
    those occurrences, precedence between the windows.
    """
    segments = [s for _, s in demo.segments]
    owners: dict[str, int] = {}
    for s in spec.subtasks:
        for a in s.actions:
            owners[a.name] = owners.get(a.name, 0) + 1
    windows: dict[str, tuple[float, float]] = {}
    problems = []
    for s in spec.subtasks:
        own = [seg for seg in segments if owners.get(seg.action) == 1 and seg.action in {a.name for a in s.actions}]
        lo = min((x.start for x in own), default=-math.inf)
        hi = max((x.end for x in own), default=math.inf)
        found: dict[str, Segment] = {}
        for a in s.actions:
            cands = [seg for seg in segments if seg.action == a.name]
            if not cands:
                problems.append(f"subtask {s.name!r}: action {a.name!r} missing")
                continue
            found[a.name] = max(cands, key=lambda x: (min(x.end, hi) - max(x.start, lo), -x.start))
        if found:
            windows[s.name] = (min(x.start for x in found.values()), max(x.end for x in found.values()))
        for c in s.constraints:
            if c.source in found and c.target in found:
                x, y = found[c.source], found[c.target]
                got = relate((x.start, x.end), (y.start, y.end), spec.margin)
                if got is not c.relation:
                    problems.append(f"subtask {s.name!r}: {c.source} {got} {c.target}, expected {c.relation}")
    for a, b in spec.precedence:
        if a in windows and b in windows and not windows[a][1] < windows[b][0]:
            problems.append(f"subtask {a!r} is not before subtask {b!r}")
    return problems


def valid_demonstrations(spec: TaskSpec, seed: int = 0) -> Iterator[Demonstration]:
    """Every valid demonstration (one per :func:`variants` item), continuous times seeded per item."""
    for i, v in enumerate(variants(spec)):
        yield demonstrate(spec, v, np.random.default_rng([seed, i]), f"{spec.name}_{i:03d}")


def sample_demonstrations(spec: TaskSpec, n: int, seed: int = 0) -> list[Demonstration]:
    """``n`` demonstrations of uniformly drawn variants (with repetition), seeded."""
    rng = np.random.default_rng(seed)
    return [demonstrate(spec, random_variant(spec, rng), rng, f"{spec.name}_{i:03d}") for i in range(n)]


# --------------------------------------------------------------------------------------------------
# Ground truth
# --------------------------------------------------------------------------------------------------


def ground_truth(spec: TaskSpec) -> TaskStructure:
    """The structure perfect inference would give for ``spec``.

    Its subtasks are the spec's (ids ``S1``.. in spec order, names the spec's subtask names), each with its
    stated relations written with basic relations; its precedence is the transitive reduction of the spec's.
    """
    ids = {s.name: f"S{i + 1}" for i, s in enumerate(spec.subtasks)}
    subtasks = []
    for s in spec.subtasks:
        threads = tuple(_threads(s))
        rels = tuple(c.basic() for c in s.constraints)
        subtasks.append(Subtask(ids[s.name], s.name, tuple(sorted(a.name for a in s.actions)), threads,
                                subtask_kind(len(threads)), rels))
    reduction = nx.transitive_reduction(_precedence_graph(spec))
    return TaskStructure(tuple(subtasks), tuple(sorted((ids[a], ids[b]) for a, b in reduction.edges)))


def save_dataset(folder: str | pathlib.Path, spec: TaskSpec, demos: Sequence[Demonstration]) -> None:
    """Write a dataset folder: ``spec.json``, ``ground_truth.json`` (``ttm-structure/1``) and
    ``demonstrations/<name>.json``, one demonstration per file, each file written atomically.

    Stale ``demonstrations/*.json`` files from an earlier, larger run are removed.
    """
    root = pathlib.Path(folder)
    out = root / "demonstrations"
    out.mkdir(parents=True, exist_ok=True)
    names = {f"{d.name}.json" for d in demos}
    for old in out.glob("*.json"):
        if old.name not in names:
            old.unlink()
    for d in demos:
        write_atomic(out / f"{d.name}.json", json.dumps(d.to_dict(), indent=1) + "\n")
    write_atomic(root / "spec.json", json.dumps(spec.to_dict(), indent=1) + "\n")
    write_atomic(root / "ground_truth.json", json.dumps(ground_truth(spec).to_dict(), indent=1) + "\n")
