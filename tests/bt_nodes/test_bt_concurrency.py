"""Optional concurrency: ``max_concurrent=2`` runs two admissible subtasks at once, one per arm."""

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from py_trees.common import Status

from bt_fakes import Leaf, World, assert_respects, bimanual, cleanup_structure, cleanup_world, dags, lift_drop, tick_until_done
from bt_nodes import AdmissibleSubtaskSelector, build_tree
from ttm.allen import Relation
from ttm.structure import TaskStructure


def test_two_unimanual_subtasks_run_at_once_one_per_arm():
    world = World(duration=3)
    structure = TaskStructure(subtasks=tuple(lift_drop(f"S{i}", o) for i, o in enumerate(("a", "b", "c", "d"), 1)))
    root = build_tree(structure, world.skills(), max_concurrent=2)
    world.tick = 1
    root.tick_once()
    assert root.running == ("a", "b")
    assert world.events == [(1, "start", "lift a", "right"), (1, "start", "lift b", "left")]
    assert root.feedback_message == "a and b running"
    ticks = tick_until_done(root, world=world) + 1
    assert root.status == Status.SUCCESS and sorted(root.done) == ["a", "b", "c", "d"]
    assert ticks == 4 * (world.duration - 1) + 1  # each arm runs four skills back to back (sharing a tick)


def test_the_paper_cleanup_with_two_arms_keeps_the_constraints_and_waits_to_retry():
    world = cleanup_world(duration=3)
    root = build_tree(cleanup_structure(), world.skills(), max_concurrent=2)
    tick_until_done(root, world=world)
    assert root.status == Status.SUCCESS and root.done == ("soy_milk", "cereal_bars", "rusk")
    assert root.attempts["cereal_bars"] == 1  # deferred once (no attempt spent), retried when the milk was cleared
    assert root.deferrals == {"cereal_bars": 1}


def test_a_bimanual_subtask_waits_for_both_arms():
    world = World(durations={"lift a": 3, "drop a": 3})
    milk = bimanual(Relation.EQUALS)
    structure = TaskStructure(subtasks=(lift_drop("S2", "a"), milk))
    root = build_tree(structure, world.skills(), max_concurrent=2)
    world.tick = 1
    root.tick_once()
    assert root.running == ("a",)  # milk needs two arms, one is busy
    tick_until_done(root, world=world)
    starts = [t for t, e, a, _ in world.events if e == "start" and a in ("hold bowl", "lift milk")]
    assert min(starts) > max(t for t, e, a, _ in world.events if e == "end" and a == "drop a") - 1


@settings(max_examples=100, deadline=None)
@given(data=st.data(), graph=dags())
def test_concurrent_runs_respect_constraints_and_arms(data, graph):
    log = []
    kids = [Leaf(n, log, ticks=data.draw(st.integers(1, 3)), fails=data.draw(st.integers(0, 2))) for n in graph]
    arms = {n: data.draw(st.sampled_from([1, 1, 2])) for n in graph}
    sel = AdmissibleSubtaskSelector("task", graph, kids, max_concurrent=2, arms=2, arms_needed=arms, retry_delay=0)
    for _ in range(200):
        sel.tick_once()
        running = [k for k in kids if k.status == Status.RUNNING]
        assert len(running) <= 2 and sum(arms[k.name] for k in running) <= 2
        assert {k.name for k in running} == set(sel.running)
        for k in running:  # nothing runs before its predecessors are done
            assert nx.ancestors(graph, k.name) <= set(sel.done)
        if sel.status != Status.RUNNING:
            break
    assert sel.status == Status.SUCCESS
    assert_respects(graph, sel.done)


def test_a_child_declaring_more_arms_than_the_robot_has_is_an_error_at_construction():
    with pytest.raises(ValueError, match=r"children need more than the robot's 2 arms: big \(3\)"):
        AdmissibleSubtaskSelector("task", nx.DiGraph(), [Leaf("a", []), Leaf("big", [])], max_concurrent=2, arms=2, arms_needed={"big": 3})
    with pytest.raises(ValueError, match="arms must be an integer >= 1"):
        AdmissibleSubtaskSelector("task", nx.DiGraph(), [Leaf("a", [])], max_concurrent=2, arms=0)
    with pytest.raises(ValueError, match=r"arms_needed names bgi, which match no child \(children: a, big\)"):
        AdmissibleSubtaskSelector("task", nx.DiGraph(), [Leaf("a", []), Leaf("big", [])], arms_needed={"bgi": 1})


def test_build_tree_declares_the_arms_of_each_subtask():
    structure = TaskStructure(subtasks=(lift_drop("S2", "a"), bimanual(Relation.EQUALS)))
    root = build_tree(structure, World().skills(), max_concurrent=2)
    assert root.arms_needed == {"a": 1, "milk": 2} and root.arms == 2
