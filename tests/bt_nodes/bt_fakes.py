"""A pure-Python fake robot for the bt_nodes tests: a table, a box, objects that hide or lie on others.

Skills take ``duration`` ticks: ``lift X`` fails "not visible" while X is hidden by an object still on
the table and "<Y> on top" while Y lies on X; ``drop X`` puts X into the box. Every start, end, failure
and cancellation is logged with the tick it happened in.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import py_trees
from hypothesis import strategies as st
from py_trees.common import Status

from ttm.allen import Relation
from ttm.structure import FixedRelation, Subtask, TaskStructure


@dataclass
class World:
    """The scene and the event log.

    Attributes:
        hidden_by: object -> the object in front of it.
        on_top: object -> the object lying on it.
        in_box: objects cleared.
        events: (tick, event, action, arm) with event in start/end/fail/cancel.
        duration: ticks a skill takes; ``durations`` overrides it per action.
    """

    hidden_by: dict[str, str] = field(default_factory=dict)
    on_top: dict[str, str] = field(default_factory=dict)
    in_box: list[str] = field(default_factory=list)
    events: list[tuple[int, str, str, str | None]] = field(default_factory=list)
    duration: int = 2
    durations: dict[str, int] = field(default_factory=dict)
    tick: int = 0

    def log(self, event: str, action: str, arm: str | None) -> None:
        self.events.append((self.tick, event, action, arm))

    def of(self, event: str) -> list[str]:
        return [a for _, e, a, _ in self.events if e == event]

    def skills(self) -> dict:
        return {verb: (lambda action, obj, hand, verb=verb: Skill(self, verb, action, obj, hand)) for verb in ("lift", "drop", "hold", "pour")}


class Skill(py_trees.behaviour.Behaviour):
    """A non-blocking fake skill of ``world.duration`` ticks."""

    def __init__(self, world: World, verb: str, action: str, obj: str | None, hand):
        super().__init__(name=action)
        self.world, self.verb, self.obj, self.hand = world, verb, obj, hand
        self.left = 0

    def initialise(self) -> None:
        self.left = self.world.durations.get(self.name, self.world.duration)
        self.feedback_message = ""
        self.world.log("start", self.name, self.hand.side if self.hand else None)

    def update(self) -> Status:
        w = self.world
        if self.verb == "lift":
            hider = w.hidden_by.get(self.obj)
            if hider is not None and hider not in w.in_box:
                self.feedback_message = "not visible"
                w.log("fail", self.name, None)
                return Status.FAILURE
            above = w.on_top.get(self.obj)
            if above is not None and above not in w.in_box:
                self.feedback_message = f"{above} on top"
                w.log("fail", self.name, None)
                return Status.FAILURE
        self.left -= 1
        if self.left > 0:
            self.feedback_message = f"{self.name}: {self.left} ticks left"
            return Status.RUNNING
        if self.verb == "drop":
            w.in_box.append(self.obj)
        self.feedback_message = "done"
        w.log("end", self.name, self.hand.side if self.hand else None)
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            self.world.log("cancel", self.name, None)


class Leaf(py_trees.behaviour.Behaviour):
    """A scripted subtask: each attempt runs ``ticks`` ticks, then succeeds unless ``fails`` says otherwise.

    Args:
        fails: how many attempts fail (None: every attempt); the first ``fails`` attempts fail.
    """

    def __init__(self, name: str, log: list, ticks: int = 1, fails: int | None = 0, reason: str = "not visible"):
        super().__init__(name=name)
        self.log, self.ticks, self.fails, self.reason = log, ticks, fails, reason
        self.attempt = 0
        self.left = 0
        self.terminated: list[Status] = []

    def initialise(self) -> None:
        self.attempt += 1
        self.left = self.ticks

    def update(self) -> Status:
        self.left -= 1
        if self.left > 0:
            return Status.RUNNING
        if self.fails is None or self.attempt <= self.fails:
            self.feedback_message = self.reason
            self.log.append(("fail", self.name))
            return Status.FAILURE
        self.feedback_message = ""
        self.log.append(("success", self.name))
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        self.terminated.append(new_status)


def lift_drop(sid: str, obj: str) -> Subtask:
    lift, drop = f"lift {obj}", f"drop {obj}"
    return Subtask(
        id=sid, name=obj, actions=tuple(sorted((lift, drop))), threads=((lift, drop),), kind="unimanual",
        relations=(FixedRelation(lift, Relation.MEETS, drop),),
    )


def cleanup_structure() -> TaskStructure:
    """The clean-up task after the weighted human demonstration: soy milk before rusk, cereal bars any time."""
    return TaskStructure(
        subtasks=(lift_drop("S1", "cereal_bars"), lift_drop("S2", "soy_milk"), lift_drop("S3", "rusk")),
        precedence=(("S2", "S3"),),
    )


def cleanup_world(duration: int = 2) -> World:
    """Figure 5 (2): the soy milk hides the cereal bars and lies on the rusk."""
    return World(hidden_by={"cereal_bars": "soy_milk"}, on_top={"rusk": "soy_milk"}, duration=duration)


def tick_until_done(root: py_trees.behaviour.Behaviour, limit: int = 200, world: World | None = None) -> int:
    """Tick ``root`` until it is SUCCESS or FAILURE; return the number of ticks."""
    for n in range(1, limit + 1):
        if world is not None:
            world.tick = n
        root.tick_once()
        if root.status in (Status.SUCCESS, Status.FAILURE):
            return n
    raise AssertionError(f"{root.name} still {root.status} after {limit} ticks")


def chain(*names: str) -> nx.DiGraph:
    g = nx.DiGraph()
    g.add_nodes_from(names)
    g.add_edges_from(zip(names, names[1:]))
    return g


def bimanual(relation: Relation) -> Subtask:
    """Left thread: hold bowl; right thread: lift milk, pour milk; ``hold bowl <relation> pour milk``."""
    return Subtask(
        id="S1", name="milk", actions=("hold bowl", "lift milk", "pour milk"),
        threads=(("hold bowl",), ("lift milk", "pour milk")), kind="bimanual",
        relations=(FixedRelation("lift milk", Relation.MEETS, "pour milk"), FixedRelation("hold bowl", relation, "pour milk")),
    )


@st.composite
def dags(draw, min_size=1, max_size=7):
    """A random DAG whose topological order is unrelated to the (default) name order."""
    n = draw(st.integers(min_size, max_size))
    names = draw(st.permutations([f"c{i}" for i in range(n)]))
    g = nx.DiGraph()
    g.add_nodes_from(names)
    for i in range(n):
        for j in range(i + 1, n):
            if draw(st.booleans()):
                g.add_edge(names[i], names[j])
    return g


def assert_respects(graph, order):
    position = {n: i for i, n in enumerate(order)}
    for a, b in graph.edges:
        if b in position:
            assert a in position and position[a] < position[b], f"{b} succeeded before {a}"
