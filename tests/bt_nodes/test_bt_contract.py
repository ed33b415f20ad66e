"""The composite's contract (issue 9), one example per point: what it is, preemption, postconditions,
deferral, exceptions, names, typed records."""

import dataclasses

import networkx as nx
import py_trees
import pytest
from py_trees.common import Status

from bt_fakes import Leaf, World, bimanual, chain, cleanup_structure, cleanup_world, lift_drop, tick_until_done
from bt_nodes import AdmissibleSubtasks, AdmissibleSubtaskSelector, Attempt, build_tree
from ttm.allen import Relation
from ttm.structure import TaskStructure


def successes(log):
    return [n for e, n in log if e == "success"]


class Raising(py_trees.behaviour.Behaviour):
    """Runs ``ticks`` ticks, raising at the tick numbered ``at``."""

    def __init__(self, name, ticks=3, at=2):
        super().__init__(name)
        self.ticks, self.at, self.n, self.initialised, self.terminated = ticks, at, 0, 0, []

    def initialise(self):
        self.initialised += 1
        self.n = 0

    def update(self):
        self.n += 1
        if self.n == self.at:
            self.at = None
            raise RuntimeError("driver crashed")
        return Status.SUCCESS if self.n >= self.ticks else Status.RUNNING

    def terminate(self, new_status):
        self.terminated.append(new_status)


class Switch(py_trees.behaviour.Behaviour):
    """RUNNING while ``state['on']``, FAILURE otherwise: a guard that fires for a while."""

    def __init__(self, name, state):
        super().__init__(name)
        self.state = state

    def update(self):
        return Status.RUNNING if self.state["on"] else Status.FAILURE


# 1. an honest composite ---------------------------------------------------------------------


def test_it_is_a_composite_of_its_own_with_a_clearer_alias():
    sel = AdmissibleSubtaskSelector("task", chain("a", "b"), [Leaf("b", []), Leaf("a", [])])
    assert isinstance(sel, py_trees.composites.Composite)
    assert not isinstance(sel, (py_trees.composites.Selector, py_trees.composites.Sequence, py_trees.composites.Parallel))
    assert AdmissibleSubtasks is AdmissibleSubtaskSelector
    assert not hasattr(sel, "memory")  # nothing a py_trees view could take for a memory selector's


def test_it_needs_every_child_where_a_memory_selector_would_stop_at_the_first_success():
    log = []
    kids = [Leaf("a", log), Leaf("b", log)]
    sel = AdmissibleSubtaskSelector("task", nx.DiGraph(), kids)
    sel.tick_once()
    assert sel.status == Status.SUCCESS and successes(log) == ["a", "b"]


# 2. resume after preemption -----------------------------------------------------------------


def guarded(selector, state):
    return py_trees.composites.Selector("root", memory=False, children=[Switch("guard", state), selector])


def guarded_until_soy_milk_done(**options):
    """The clean-up under a guard, ticked until the soy milk is done; returns (world, selector, guard state, root, tick)."""
    world = cleanup_world(duration=3)
    selector = build_tree(cleanup_structure(), world.skills(), name="clean up", **options)
    state = {"on": False}
    root = guarded(selector, state)
    n = 0
    while selector.done != ("soy_milk",):
        n += 1
        world.tick = n
        root.tick_once()
    return world, selector, state, root, n


def test_under_a_higher_priority_guard_it_resumes_and_never_repeats_a_finished_subtask():
    world, selector, state, root, n = guarded_until_soy_milk_done()
    assert selector.running == ("cereal_bars",)
    state["on"] = True  # the guard fires for a moment, in the middle of the cereal bars
    world.tick = n = n + 1
    root.tick_once()
    assert selector.status == Status.INVALID and world.of("cancel") == ["lift cereal_bars"]
    assert selector.history[-1].status == "interrupted" and selector.attempts == {"soy_milk": 1}
    state["on"] = False
    for n in range(n + 1, n + 60):
        world.tick = n
        root.tick_once()
        if root.status != Status.RUNNING:
            break
    assert root.status == Status.SUCCESS and selector.done == ("soy_milk", "cereal_bars", "rusk")
    assert world.of("start").count("lift soy_milk") == 1  # never lifted out of the box again
    assert [a.status for a in selector.history if a.child == "cereal_bars"] == ["deferred", "interrupted", "success"]


def test_resume_false_restores_reset_on_stop():
    world, selector, state, root, n = guarded_until_soy_milk_done(resume=False)
    state["on"] = True
    root.tick_once()
    state["on"] = False
    world.tick = n + 2
    root.tick_once()
    assert selector.done == () and selector.history == ()  # a new run: the records were reset


def test_inside_a_parallel_whose_sibling_fails_it_resumes_when_the_parallel_runs_again():
    log = []
    kids = [Leaf("a", log, ticks=1), Leaf("b", log, ticks=3), Leaf("c", log, ticks=1)]
    selector = AdmissibleSubtaskSelector("task", chain("a", "b", "c"), kids)
    sibling = py_trees.behaviours.StatusQueue("sibling", queue=[Status.RUNNING, Status.FAILURE], eventually=Status.RUNNING)
    par = py_trees.composites.Parallel("par", policy=py_trees.common.ParallelPolicy.SuccessOnSelected([selector]), children=[selector, sibling])
    par.tick_once()
    assert selector.done == ("a",) and selector.running == ("b",)
    par.tick_once()  # the sibling fails: the parallel fails and halts the selector
    assert par.status == Status.FAILURE and selector.status == Status.INVALID
    assert kids[1].terminated[-1] == Status.INVALID
    for _ in range(5):
        par.tick_once()
        if par.status == Status.SUCCESS:
            break
    assert par.status == Status.SUCCESS and successes(log) == ["a", "b", "c"]
    assert kids[0].attempt == 1 and [a.status for a in selector.history if a.child == "b"] == ["interrupted", "success"]


def test_under_a_timeout_that_fires_it_resumes_on_the_next_try(monkeypatch):
    now = {"t": 0.0}
    monkeypatch.setattr(py_trees.decorators.time, "monotonic", lambda: now["t"])
    log = []
    kids = [Leaf(n, log, ticks=3) for n in ("a", "b", "c")]
    selector = AdmissibleSubtaskSelector("task", chain("a", "b", "c"), kids, clock=lambda: now["t"])
    timeout = py_trees.decorators.Timeout("timeout", selector, duration=2.5)
    for _ in range(30):
        timeout.tick_once()  # a then b ... until the timeout fires in the middle of c
        now["t"] += 1.0
        if timeout.status == Status.FAILURE:
            break
    assert timeout.status == Status.FAILURE and selector.status == Status.INVALID
    done = selector.done
    assert done == ("a",) and selector.history[-1] == Attempt("b", 3, 4, "interrupted", "preempted", 2.0, 3.0)
    for _ in range(30):
        timeout.tick_once()
        now["t"] += 1.0
        if timeout.status == Status.SUCCESS:
            break
    assert timeout.status == Status.SUCCESS and successes(log) == ["a", "b", "c"]
    assert [k.attempt for k in kids if k.name in done] == [1] * len(done)  # finished work is not repeated


# 3. postconditions: a human co-worker ---------------------------------------------------------


def test_a_co_worker_who_clears_an_object_completes_that_subtask_and_the_robot_never_touches_it():
    world = cleanup_world(duration=3)
    done_when = {o: (lambda o=o: o in world.in_box) for o in ("cereal_bars", "soy_milk", "rusk")}
    selector = build_tree(cleanup_structure(), world.skills(), name="clean up", done_when=done_when)
    for n in range(1, 60):
        world.tick = n
        if n == 3:  # while the robot clears the soy milk, the co-worker puts the rusk into the box
            world.in_box.append("rusk")
        selector.tick_once()
        if selector.status != Status.RUNNING:
            break
    assert selector.status == Status.SUCCESS
    assert not [a for _, _, a, _ in world.events if a.endswith("rusk")]  # never started a rusk skill
    assert selector.skipped == ("rusk",) and set(selector.done) == {"soy_milk", "cereal_bars", "rusk"}
    assert "rusk" not in {a.child for a in selector.history}


def test_a_postcondition_that_already_holds_skips_the_subtask_and_one_that_stops_holding_makes_it_pending():
    log = []
    state = {"a": True, "b": False}
    kids = [Leaf("a", log), Leaf("b", log, ticks=2), Leaf("c", log, ticks=3)]
    sel = AdmissibleSubtaskSelector("task", chain("a", "b", "c"), kids, done_when={"a": lambda: state["a"], "b": lambda: state["b"]})
    sel.tick_once()
    assert sel.done == ("a",) and sel.skipped == ("a",) and sel.running == ("b",) and kids[0].attempt == 0
    sel.tick_once()  # b succeeds; its postcondition does not hold yet (an object still falling): it stays done
    assert sel.done == ("a", "b") and sel.running == ("c",)
    state["b"] = True
    sel.tick_once()
    state["a"] = False  # someone took a out again while c runs: a becomes pending, and runs
    sel.tick_once()
    assert sel.status == Status.SUCCESS
    assert successes(log) == ["b", "c", "a"] and sel.done == ("b", "c", "a")


# 4. deferral is not failure -------------------------------------------------------------------


def test_unrelated_successes_do_not_use_up_the_attempts_of_a_hidden_object():
    """Two free objects demonstrated before the occluder: the hidden bars wait, then succeed."""
    world = World(hidden_by={"cereal_bars": "soy_milk"}, duration=1)
    subtasks = tuple(lift_drop(f"S{i}", o) for i, o in enumerate(("rusk", "jam", "cereal_bars", "soy_milk"), 1))
    root = build_tree(TaskStructure(subtasks=subtasks), world.skills(), order=["cereal_bars", "rusk", "jam", "soy_milk"])
    tick_until_done(root, world=world)
    assert root.status == Status.SUCCESS and root.done[-1] == "cereal_bars"
    assert root.deferrals["cereal_bars"] == 3 and root.attempts["cereal_bars"] == 1


def test_waiting_is_bounded_by_max_deferrals():
    log = []
    kids = [Leaf("hidden", log, fails=None)] + [Leaf(f"f{i}", log) for i in range(5)]
    sel = AdmissibleSubtaskSelector("task", nx.DiGraph(), kids, max_deferrals=2, retries=2, retry_delay=0, order=["hidden"])
    tick_until_done(sel)
    assert sel.status == Status.FAILURE
    assert sel.deferrals == {"hidden": 2} and sel.attempts["hidden"] == 2
    assert sel.feedback_message == "deadlock: hidden failed 2 times (not visible) after 2 deferrals"


def test_wait_reasons_are_prefixes_and_configurable():
    log = []
    kids = [Leaf("a", log, fails=1, reason="blocked: soy_milk on top"), Leaf("b", log, ticks=2)]
    sel = AdmissibleSubtaskSelector("task", nx.DiGraph(), kids)
    sel.tick_once()
    assert sel.deferred == {"a": "blocked: soy_milk on top"} and sel.attempts == {"b": 1}
    log = []
    kids = [Leaf("a", log, fails=1, reason="blocked: soy_milk on top"), Leaf("b", log, ticks=2)]
    sel = AdmissibleSubtaskSelector("task2", nx.DiGraph(), kids, wait_reasons=("occluded",))
    sel.tick_once()
    assert sel.deferred == {} and sel.failures == {"a": "blocked: soy_milk on top"} and sel.attempts == {"a": 1, "b": 1}


def test_a_real_failure_is_not_retried_at_the_same_instant_but_after_a_change_or_the_retry_delay():
    now = {"t": 0.0}
    log = []
    kids = [Leaf("a", log, fails=2, reason="unreachable"), Leaf("b", log)]
    sel = AdmissibleSubtaskSelector("task", chain("a", "b"), kids, retry_delay=0.5, clock=lambda: now["t"])
    for _ in range(3):  # same instant: no retry
        sel.tick_once()
    assert [e for e in log] == [("fail", "a")] and sel.retry_at == {"a": 0.5}
    assert sel.feedback_message == "retrying a at 0.5 (unreachable)"
    now["t"] = 0.5
    sel.tick_once()
    assert log == [("fail", "a"), ("fail", "a")]
    now["t"] = 1.0
    tick_until_done(sel)
    assert sel.status == Status.SUCCESS
    ends = [(a.status, a.end_time) for a in sel.history if a.child == "a"]
    assert ends == [("failure", 0.0), ("failure", 0.5), ("success", 1.0)]


def test_a_failed_child_is_retried_in_the_same_tick_after_another_childs_success():
    log = []
    kids = [Leaf("a", log, fails=1, reason="slipped"), Leaf("b", log)]
    sel = AdmissibleSubtaskSelector("task", nx.DiGraph(), kids, retry_delay=None)
    sel.tick_once()
    assert log == [("fail", "a"), ("success", "b"), ("success", "a")] and sel.status == Status.SUCCESS


def test_without_a_retry_delay_a_failure_nothing_can_change_is_a_deadlock_at_once():
    log = []
    sel = AdmissibleSubtaskSelector("task", chain("a", "b"), [Leaf("a", log, fails=None, reason="too heavy"), Leaf("b", log)], retry_delay=None)
    sel.tick_once()
    assert sel.status == Status.FAILURE and sel.feedback_message == "deadlock: a failed 1 time (too heavy); b waits for a"


# 5. robust ticking ----------------------------------------------------------------------------


def test_a_raising_child_leaves_the_other_running_child_running_with_its_attempt():
    log = []
    first, second = Leaf("first", log, ticks=4), Raising("second", ticks=3, at=2)
    sel = AdmissibleSubtaskSelector("task", nx.DiGraph(), [first, second], max_concurrent=2, arms=2, arms_needed={"first": 1, "second": 1})
    sel.tick_once()
    assert sel.running == ("first", "second")
    with pytest.raises(RuntimeError, match="driver crashed"):
        sel.tick_once()
    assert sel.running == ("first", "second") and sel.attempts == {"first": 1, "second": 1}
    assert first.status == Status.RUNNING and first.terminated == []
    sel.tick_once()
    tick_until_done(sel)
    assert sel.status == Status.SUCCESS and first.attempt == 1 and second.initialised == 1
    assert [a.child for a in sel.history] == ["second", "first"]


def test_an_exception_propagates_like_in_py_trees_and_a_stop_halts_every_running_child():
    first, second = Leaf("first", [], ticks=4), Raising("second", ticks=3, at=1)
    sel = AdmissibleSubtaskSelector("task", nx.DiGraph(), [first, second], max_concurrent=2, arms=2, arms_needed={"first": 1, "second": 1})
    with pytest.raises(RuntimeError):
        sel.tick_once()
    sel.stop(Status.INVALID)
    assert first.terminated == [Status.INVALID] and sel.running == ()


# 6. names -------------------------------------------------------------------------------------


def test_names_that_sanitise_to_one_namespace_are_refused_naming_both():
    AdmissibleSubtaskSelector("clean up", nx.DiGraph(), [])
    with pytest.raises(ValueError, match=r"selectors 'clean up' and 'clean-up' would share the blackboard namespace /admissible/clean_up"):
        AdmissibleSubtaskSelector("clean-up", nx.DiGraph(), [])
    AdmissibleSubtaskSelector("clean_up", nx.DiGraph(), [], namespace="/admissible/other")


def test_build_tree_gives_every_behaviour_its_own_name():
    milk = dataclasses.replace(bimanual(Relation.EQUALS), id="S4")
    root = build_tree(TaskStructure(subtasks=cleanup_structure().subtasks + (milk,)), World().skills())
    names = [b.name for b in root.iterate()]
    assert len(names) == len(set(names))
    assert {"acquire hand (soy_milk)", "acquire hand (milk thread 1)", "acquire hand (milk thread 2)"} <= set(names)
    writers = {py_trees.blackboard.Blackboard.clients[w] for w in py_trees.blackboard.Blackboard.metadata["/hands/holders"].write}
    assert "acquire hand (rusk)" in writers


def test_a_digraph_edited_in_place_takes_effect_at_the_next_choice():
    log = []
    g = chain("a", "b", "c")
    sel = AdmissibleSubtaskSelector("task", g, [Leaf(n, log, ticks=2) for n in "abc"])
    sel.tick_once()
    g.remove_edge("b", "c")
    g.add_edge("c", "b")
    tick_until_done(sel)
    assert successes(log) == ["a", "c", "b"]


# 7. typed records -----------------------------------------------------------------------------


def test_history_is_typed_and_mirrored_on_the_blackboard():
    world = cleanup_world()
    root = build_tree(cleanup_structure(), world.skills(), name="clean up", clock=lambda: float(world.tick))
    tick_until_done(root, world=world)
    first = root.history[0]
    assert isinstance(first, Attempt) and first == Attempt("cereal_bars", 1, 1, "deferred", "not visible", 1.0, 1.0)
    assert [a.status for a in root.history] == ["deferred", "success", "success", "success"]
    assert all(a.start_tick <= a.end_tick for a in root.history)
    assert py_trees.blackboard.Blackboard.get("/admissible/clean_up/history") == root.history
    with pytest.raises(AttributeError):
        first.status = "success"


def test_a_bimanual_subtask_passes_its_failing_skills_reason_up():
    world = World(on_top={"milk": "lid"})
    milk = bimanual(Relation.EQUALS)
    root = build_tree(TaskStructure(subtasks=(milk,)), world.skills(), retries=1, retry_delay=None)
    tick_until_done(root, world=world)
    assert root.children[0].feedback_message == "lid on top"
    assert root.feedback_message == "deadlock: milk failed 1 time (lid on top)"


def test_the_selector_reads_only_the_childs_own_message():
    class Quiet(py_trees.composites.Sequence):
        """A subtree that does not pass its leaf's reason up."""

    leaf = Leaf("inner", [], fails=None, reason="slipped")
    root = AdmissibleSubtaskSelector("task", nx.DiGraph(), [Quiet("quiet", memory=True, children=[leaf])], retries=1, retry_delay=None)
    root.tick_once()
    assert root.feedback_message == "deadlock: quiet failed 1 time (quiet failed without a message)"


def test_bad_numbers_and_names_are_errors_at_construction():
    for kwargs, message in (
        (dict(max_deferrals=-1), "max_deferrals must be an integer >= 0"),
        (dict(retry_delay=-1.0), "retry_delay must be >= 0 or None"),
        (dict(done_when={"x": lambda: True}), "done_when names x, which match no child"),
    ):
        with pytest.raises(ValueError, match=message):
            AdmissibleSubtaskSelector("task", nx.DiGraph(), [Leaf("a", [])], **kwargs)



# 8. choices in O(changed) -------------------------------------------------------------------


def test_unchanged_constraints_are_compiled_once_and_a_change_once_more(monkeypatch):
    import bt_nodes.constraints as constraints_module

    calls = []
    real = constraints_module._compile
    monkeypatch.setattr(constraints_module, "_compile", lambda *a: calls.append(1) or real(*a))
    g = nx.DiGraph([(f"c{i}", f"c{i + 1}") for i in range(29)])
    log = []
    sel = AdmissibleSubtaskSelector("task", g, [Leaf(f"c{i}", log) for i in range(30)])
    sel.tick_once()  # 30 choices in one tick
    assert sel.status == Status.SUCCESS and len(calls) == 1
    structure = cleanup_structure()
    sel = AdmissibleSubtaskSelector("task2", lambda: TaskStructure(structure.subtasks, structure.precedence), [Leaf(n, log) for n in ("cereal_bars", "soy_milk", "rusk")])
    sel.tick_once()  # a new but equal structure at every choice
    assert sel.status == Status.SUCCESS and len(calls) == 2
    g.add_edge("c0", "c5")  # an edit in place: noticed at the next choice
    sel = AdmissibleSubtaskSelector("task3", g, [Leaf(f"c{i}", log) for i in range(30)])
    g.remove_edge("c0", "c5")
    sel.tick_once()
    assert len(calls) == 4
