"""AdmissibleSubtaskSelector: choice, fallback, retries, deadlock, records and py_trees idioms."""

import networkx as nx
import py_trees
import pytest
from py_trees.common import Status

from bt_fakes import Leaf, chain, cleanup_structure, tick_until_done
from bt_nodes import AdmissibleSubtaskSelector


def leaves(log, **spec):
    """Leaf per name: spec value is (ticks, fails)."""
    return [Leaf(name, log, ticks=t, fails=f) for name, (t, f) in spec.items()]


def successes(log):
    return [n for e, n in log if e == "success"]


def test_choose_by_demonstrated_order_and_tick_in_the_same_tick():
    log = []
    sel = AdmissibleSubtaskSelector("task", cleanup_structure(), leaves(log, rusk=(2, 0), soy_milk=(2, 0), cereal_bars=(2, 0)))
    sel.tick_once()
    assert sel.status == Status.RUNNING
    assert sel.running == ("cereal_bars",) and sel.current_child.name == "cereal_bars"
    assert sel.attempts == {"cereal_bars": 1}
    tick_until_done(sel)
    assert successes(log) == ["cereal_bars", "soy_milk", "rusk"]
    assert sel.status == Status.SUCCESS and sel.done == ("cereal_bars", "soy_milk", "rusk")
    assert sel.feedback_message == "all 3 subtasks done: cereal_bars, soy_milk, rusk"


def test_failure_defers_and_tries_the_next_admissible_child_in_the_same_tick():
    log = []
    kids = leaves(log, cereal_bars=(1, 1), soy_milk=(2, 0), rusk=(2, 0))
    sel = AdmissibleSubtaskSelector("task", cleanup_structure(), kids)
    sel.tick_once()
    assert log == [("fail", "cereal_bars")]
    assert sel.running == ("soy_milk",) and sel.deferred == {"cereal_bars": "not visible"}
    assert sel.feedback_message == "soy_milk running; deferred: cereal_bars (not visible)"
    sel.tick_once()  # soy milk succeeds: cereal bars admissible again and preferred to rusk
    assert successes(log) == ["soy_milk", "cereal_bars"] and sel.deferred == {} and sel.running == ("rusk",)
    tick_until_done(sel)
    assert successes(log) == ["soy_milk", "cereal_bars", "rusk"]
    assert sel.attempts == {"cereal_bars": 1, "soy_milk": 1, "rusk": 1}  # a wait spends no attempt
    assert sel.failures == {} and sel.deferrals == {"cereal_bars": 1}


def test_deferred_child_is_retried_directly_when_nothing_else_is_admissible():
    log = []
    sel = AdmissibleSubtaskSelector("task", chain("a", "b"), leaves(log, a=(1, 2), b=(1, 0)), retry_delay=0)
    sel.tick_once()  # nothing else can progress: the wait counts as a failure
    assert sel.status == Status.RUNNING and sel.current_child is None
    assert sel.feedback_message == "retrying a next tick (not visible)"
    n = tick_until_done(sel)
    assert successes(log) == ["a", "b"] and sel.attempts["a"] == 3 and n == 2  # one retry per tick


def test_deadlock_message_names_the_exhausted_child_and_who_waits():
    log = []
    strict = chain("cereal_bars", "soy_milk", "rusk")
    sel = AdmissibleSubtaskSelector("task", strict, leaves(log, cereal_bars=(1, None), soy_milk=(1, 0), rusk=(1, 0)), retry_delay=0)
    tick_until_done(sel)
    assert sel.status == Status.FAILURE
    assert sel.feedback_message == "deadlock: cereal_bars failed 3 times (not visible); soy_milk waits for cereal_bars; rusk waits for soy_milk"
    assert sel.exhausted() == ("cereal_bars",)


def test_deadlock_comes_after_everything_independent_is_done():
    log = []
    sel = AdmissibleSubtaskSelector("task", cleanup_structure(), leaves(log, cereal_bars=(1, None), soy_milk=(1, 0), rusk=(1, 0)), retries=2, retry_delay=0)
    tick_until_done(sel)
    assert successes(log) == ["soy_milk", "rusk"]
    assert sel.feedback_message == "deadlock: cereal_bars failed 2 times (not visible) after 2 deferrals"


def test_a_cycle_in_the_constraints_is_a_deadlock_that_says_so():
    g = nx.DiGraph([("a", "b"), ("b", "a")])
    g.add_node("c")
    log = []
    sel = AdmissibleSubtaskSelector("task", g, leaves(log, a=(1, 0), b=(1, 0), c=(1, 0)))
    tick_until_done(sel)
    assert successes(log) == ["c"]
    assert sel.feedback_message == (
        "deadlock: a waits for b (a cycle in the constraints); b waits for a (a cycle in the constraints)"
    )


def test_running_child_is_not_preempted_and_a_constraint_change_changes_the_next_choice():
    log = []
    graph = {"now": chain("a", "c", "b")}  # as read first: c before b
    calls = []

    def constraints():
        calls.append(1)
        return graph["now"]

    sel = AdmissibleSubtaskSelector("task", constraints, leaves(log, a=(3, 0), b=(2, 0), c=(2, 0)))
    sel.tick_once()
    assert sel.running == ("a",)
    graph["now"] = chain("b", "c", "a")  # a must now come last, but it runs: no preemption
    before = len(calls)
    sel.tick_once()
    assert sel.running == ("a",) and len(calls) == before  # a running child needs no new choice
    sel.tick_once()  # a succeeds; the old constraints would pick c, the new ones b
    assert successes(log) == ["a"] and sel.running == ("b",)
    tick_until_done(sel)
    assert successes(log) == ["a", "b", "c"]


def test_order_list_and_key_function():
    log = []
    g = nx.DiGraph()
    g.add_nodes_from("abc")
    sel = AdmissibleSubtaskSelector("task", g, leaves(log, a=(1, 0), b=(1, 0), c=(1, 0)), order=["c"])
    tick_until_done(sel)
    assert successes(log) == ["c", "a", "b"]  # unlisted ones after, by name
    log.clear()
    rank = {"a": 2, "b": 0, "c": 1}
    sel = AdmissibleSubtaskSelector("task2", g.copy(), leaves(log, a=(1, 0), b=(1, 0), c=(1, 0)), order=rank.get)
    tick_until_done(sel)
    assert successes(log) == ["b", "c", "a"]


def test_order_may_name_subtasks_by_id_and_children_match_by_id():
    log = []
    kids = [Leaf("S1", log), Leaf("soy_milk", log), Leaf("rusk", log)]  # cereal bars matched by id
    sel = AdmissibleSubtaskSelector("task", cleanup_structure(), kids, order=["S3", "S2"])
    tick_until_done(sel)
    assert successes(log) == ["soy_milk", "rusk", "S1"]  # S3 preferred but waits for S2


def test_records_on_the_blackboard():
    log = []
    sel = AdmissibleSubtaskSelector("my task", cleanup_structure(), leaves(log, cereal_bars=(1, 1), soy_milk=(2, 0), rusk=(1, 0)))
    assert sel.namespace == "/admissible/my_task"
    bb = py_trees.blackboard.Blackboard
    assert not bb.exists("/admissible/my_task/done")  # published by the lifecycle, not by __init__
    sel.tick_once()
    assert bb.get("/admissible/my_task/running") == ["soy_milk"]
    assert bb.get("/admissible/my_task/deferred") == {"cereal_bars": "not visible"}
    assert bb.get("/admissible/my_task/deferrals") == {"cereal_bars": 1}
    assert bb.get("/admissible/my_task/attempts") == {"soy_milk": 1}
    tick_until_done(sel)
    assert bb.get("/admissible/my_task/done") == ["soy_milk", "cereal_bars", "rusk"]
    assert bb.get("/admissible/my_task/failures") == {}
    assert bb.get("/admissible/my_task/running") == []
    assert bb.get("/admissible/my_task/history") == sel.history and len(sel.history) == 4


def test_halting_stops_the_running_child_and_a_new_run_starts_fresh():
    log = []
    kids = leaves(log, cereal_bars=(5, 0), soy_milk=(1, 0), rusk=(1, 0))
    sel = AdmissibleSubtaskSelector("task", cleanup_structure(), kids)
    sel.tick_once()
    sel.stop(Status.INVALID)
    assert kids[0].terminated[-1] == Status.INVALID and kids[0].status == Status.INVALID
    assert sel.running == () and sel.current_child is None
    sel.tick_once()
    assert sel.attempts == {"cereal_bars": 1} and kids[0].attempt == 2
    tick_until_done(sel)
    sel.tick_once()  # ticking a finished selector starts a new run
    assert sel.done == () and sel.running == ("cereal_bars",)


def test_stop_on_terminal_states_calls_terminate():
    class Recording(AdmissibleSubtaskSelector):
        def terminate(self, new_status):
            self.seen = new_status

    sel = Recording("task", chain("a"), [Leaf("a", [])])
    sel.tick_once()
    assert sel.status == Status.SUCCESS and sel.seen == Status.SUCCESS


def test_visitors_see_every_child_tick_and_the_tip_is_the_running_leaf():
    log = []
    kids = leaves(log, cereal_bars=(1, 1), soy_milk=(2, 0), rusk=(1, 0))
    sel = AdmissibleSubtaskSelector("task", cleanup_structure(), kids)
    tree = py_trees.trees.BehaviourTree(sel)
    snapshot = py_trees.visitors.SnapshotVisitor()
    tree.add_visitor(snapshot)
    tree.tick()
    assert set(snapshot.visited) == {sel.id, kids[0].id, kids[1].id}
    assert tree.tip() is kids[1]


def test_empty_selector_succeeds():
    sel = AdmissibleSubtaskSelector("task", nx.DiGraph(), [])
    sel.tick_once()
    assert sel.status == Status.SUCCESS


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(constraints=chain("a", "typo")), "the constraints name typo, which match no child (children: a, b)"),
        (dict(constraints=chain("a", "b"), retries=0), "retries must be an integer >= 1"),
    ],
)
def test_bad_configuration_is_reported_at_construction(kwargs, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        AdmissibleSubtaskSelector("task", children=[Leaf("a", []), Leaf("b", [])], **kwargs)


def test_duplicate_child_names_and_wrong_constraint_types_are_errors():
    with pytest.raises(ValueError, match="duplicates: a"):
        AdmissibleSubtaskSelector("task", nx.DiGraph(), [Leaf("a", []), Leaf("a", [])])
    with pytest.raises(TypeError, match="got dict"):
        AdmissibleSubtaskSelector("task", {"a": "b"}, [Leaf("a", [])])


def test_a_callable_naming_no_child_on_the_first_read_is_an_error():
    """A typo (child ``soymilk``, subtask ``soy_milk``) would silently drop a constraint: refused."""
    g = chain("soy_milk", "rusk")
    sel = AdmissibleSubtaskSelector("task", lambda: g, leaves([], soymilk=(1, 0), rusk=(1, 0)))
    with pytest.raises(ValueError, match=r"task: the constraints name soy_milk, which match no child \(children: soymilk, rusk\)"):
        sel.tick_once()


def test_a_subtask_new_to_the_model_mid_run_warns_once_and_keeps_precedence_through_it(caplog):
    log = []
    g = {"now": chain("c", "b")}
    g["now"].add_node("a")
    sel = AdmissibleSubtaskSelector("task", lambda: g["now"], leaves(log, a=(1, 0), b=(1, 0), c=(2, 0)), order=["c", "a", "b"])
    sel.tick_once()
    assert sel.running == ("c",)
    g["now"] = chain("c", "b", "x", "a")  # x is new in the model and has no child yet
    with caplog.at_level("WARNING", logger="bt_nodes.selector"):
        tick_until_done(sel)
    assert successes(log) == ["c", "b", "a"]  # a is preferred to b, but waits for it through x
    warnings = [r.getMessage() for r in caplog.records]
    assert warnings == ["task: the constraints name x, which match no child (children: a, b, c); precedence through them still holds"]


def test_admissible_lists_the_children_that_could_start_now():
    log = []
    sel = AdmissibleSubtaskSelector("task", cleanup_structure(), leaves(log, cereal_bars=(1, 1), soy_milk=(2, 0), rusk=(1, 0)))
    assert sel.admissible() == ["cereal_bars", "soy_milk"]
    sel.tick_once()  # cereal bars deferred, soy milk running
    assert sel.admissible() == []


def test_children_changed_between_ticks():
    log = []
    g = {"now": chain("a", "b")}
    kids = leaves(log, a=(3, 0), b=(1, 0))
    sel = AdmissibleSubtaskSelector("task", lambda: g["now"], kids)
    sel.tick_once()
    sel.remove_child(kids[0])  # the running child goes: it is halted, and the selector carries on
    assert kids[0].terminated[-1] == Status.INVALID
    g["now"] = nx.DiGraph([("c", "b")])
    sel.add_child(Leaf("c", log, ticks=2))
    sel.tick_once()
    assert sel.running == ("c",)
    tick_until_done(sel)
    assert sel.status == Status.SUCCESS and sel.done == ("c", "b")
