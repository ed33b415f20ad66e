"""Property tests of the selector over random DAGs, transient and permanent failures, model changes, halts."""

import networkx as nx
import py_trees
from hypothesis import given, settings
from hypothesis import strategies as st
from py_trees.common import Status

from bt_fakes import Leaf, World, assert_respects, dags, lift_drop
from bt_nodes import AdmissibleSubtaskSelector, build_tree
from ttm.structure import TaskStructure

RETRIES = 3


def run(sel, limit):
    for n in range(1, limit + 1):
        sel.tick_once()
        if sel.status != Status.RUNNING:
            return n
    raise AssertionError(f"still running after {limit} ticks")


@settings(max_examples=150, deadline=None)
@given(data=st.data(), graph=dags())
def test_transient_failures_never_violate_a_constraint_and_the_run_completes(data, graph):
    log = []
    spec = {n: (data.draw(st.integers(1, 3)), data.draw(st.integers(0, RETRIES - 1))) for n in graph}
    kids = [Leaf(n, log, ticks=t, fails=f, reason="slipped") for n, (t, f) in spec.items()]
    sel = AdmissibleSubtaskSelector("task", graph, kids, retries=RETRIES, retry_delay=0)
    ticks = run(sel, limit=sum(t * (f + 1) for t, f in spec.values()) + 1)
    assert sel.status == Status.SUCCESS
    order = [n for e, n in log if e == "success"]
    assert sorted(order) == sorted(graph) and tuple(order) == sel.done
    assert_respects(graph, order)
    assert sel.attempts == {n: f + 1 for n, (_, f) in spec.items()}
    assert ticks >= max(t for t, _ in spec.values())


@settings(max_examples=150, deadline=None)
@given(data=st.data(), graph=dags())
def test_a_permanent_failure_deadlocks_after_everything_independent_is_done(data, graph):
    log = []
    broken = data.draw(st.sampled_from(sorted(graph)))
    spec = {n: (data.draw(st.integers(1, 3)), None if n == broken else data.draw(st.integers(0, RETRIES - 1))) for n in graph}
    kids = [Leaf(n, log, ticks=t, fails=f, reason="slipped") for n, (t, f) in spec.items()]
    sel = AdmissibleSubtaskSelector("task", graph, kids, retries=RETRIES, retry_delay=0)
    bound = sum(t * RETRIES for t, _ in spec.values()) + 1
    run(sel, limit=bound)
    assert sel.status == Status.FAILURE
    assert sel.feedback_message.startswith(f"deadlock: {broken} failed {RETRIES} times (slipped)")
    blocked = nx.descendants(graph, broken) | {broken}
    assert set(sel.done) == set(graph) - blocked
    assert_respects(graph, sel.done)
    for n in sorted(blocked - {broken}):
        assert f"{n} waits for " in sel.feedback_message
    assert sel.attempts[broken] == RETRIES


def admissible(graph, done):
    return sorted(n for n in graph if n not in done and nx.ancestors(graph, n) <= set(done))


@settings(max_examples=150, deadline=None)
@given(data=st.data(), first=dags(min_size=2, max_size=6))
def test_a_mid_run_constraint_change_changes_the_next_choice(data, first):
    names = sorted(first)
    second = nx.DiGraph()
    second.add_nodes_from(names)
    order = data.draw(st.permutations(names))
    second.add_edges_from((a, b) for a, b in zip(order, order[1:]) if data.draw(st.booleans()))
    switch_at = data.draw(st.integers(1, len(names)))
    current = {"graph": first}
    starts = []

    class Recorded(Leaf):
        def initialise(self):
            starts.append((self.name, sel.done, current["graph"]))
            super().initialise()

        def update(self):
            status = super().update()
            if status == Status.SUCCESS and len(sel.done) + 1 >= switch_at:
                current["graph"] = second  # the model changes as this subtask ends, within the tick
            return status

    log = []
    kids = [Recorded(n, log, ticks=data.draw(st.integers(1, 2))) for n in names]
    sel = AdmissibleSubtaskSelector("task", lambda: current["graph"], kids)
    run(sel, limit=2 * len(names))
    assert sel.status == Status.SUCCESS
    assert any(g is second for _, _, g in starts) == (switch_at < len(names))
    for name, done, graph in starts:  # every choice is the first admissible child under the graph of its time
        assert name == admissible(graph, done)[0]


@settings(max_examples=60, deadline=None)
@given(data=st.data(), graph=dags(max_size=5))
def test_halting_mid_subtask_terminates_the_running_leaf_and_frees_the_arm(data, graph):
    ids = {n: f"S{i + 1}" for i, n in enumerate(sorted(graph))}
    structure = TaskStructure(
        subtasks=tuple(lift_drop(ids[n], n) for n in sorted(graph)),
        precedence=tuple((ids[a], ids[b]) for a, b in graph.edges),
    )
    world = World(duration=data.draw(st.integers(2, 4)))
    root = build_tree(structure, world.skills())
    halt_at = data.draw(st.integers(1, 2 * len(graph) * (world.duration - 1)))  # consecutive skills share a tick
    for n in range(1, halt_at + 1):
        world.tick = n
        root.tick_once()
    running = [b for b in root.iterate() if b.status == Status.RUNNING and not b.children]
    assert len(running) == 1
    root.stop(Status.INVALID)
    assert world.of("cancel") == [running[0].name]
    assert all(b.status == Status.INVALID for b in root.iterate())
    assert set(py_trees.blackboard.Blackboard.get("/hands/holders").values()) == {None}
