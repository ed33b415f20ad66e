"""Issue 9's acceptance properties over random DAGs, failures, deferrals, preemptions and co-worker completions.

For any run: no child starts before its predecessors are done, no done child runs again, no arm is
double-booked, the run ends in SUCCESS or in a deadlock that names every pending child, and each child
started is the first admissible one by ``order``.
"""

import networkx as nx
import py_trees
from hypothesis import given, settings
from hypothesis import strategies as st
from py_trees.common import Status

from bt_fakes import dags
from bt_nodes import AdmissibleSubtaskSelector

OUTCOMES = ("success", "slipped", "not visible", "blocked: lid on top")


class Scripted(py_trees.behaviour.Behaviour):
    """Each attempt runs ``ticks`` ticks and ends as the script says (success once it is used up)."""

    def __init__(self, name, ticks, script, run):
        super().__init__(name)
        self.ticks, self.script, self.run = ticks, list(script), run
        self.left = 0

    def initialise(self):
        self.run.started(self)
        self.left = self.ticks

    def update(self):
        self.left -= 1
        if self.left > 0:
            return Status.RUNNING
        outcome = self.script.pop(0) if self.script else "success"
        if outcome == "success":
            self.run.state[self.name] = True  # the object is where it belongs now
            return Status.SUCCESS
        self.feedback_message = outcome
        return Status.FAILURE


class Run:
    """One random run and the checks made at every start and every tick."""

    def __init__(self, graph, order, arms):
        self.graph, self.order, self.arms = graph, order, arms
        self.state = {n: False for n in graph}
        self.sel: AdmissibleSubtaskSelector | None = None
        self.starts: list[tuple[int, str]] = []  # (tick, child)
        self.now = 0

    def started(self, child):
        sel, n = self.sel, child.name
        assert n not in sel.done, f"{n} ran again after it was done"
        assert nx.ancestors(self.graph, n) <= set(sel.done), f"{n} started before its predecessors"
        if sel.max_concurrent == 1:  # every other admissible child comes later in the order
            rank = {c: i for i, c in enumerate(self.order)}
            assert all(rank[n] < rank[m] for m in sel.admissible()), (n, sel.admissible())
        self.starts.append((self.now, n))

    def check_arms(self):
        running = self.sel.running
        assert sum(self.arms[n] for n in running) <= 2, running


@settings(max_examples=200, deadline=None)
@given(data=st.data(), graph=dags(max_size=6))
def test_random_runs_keep_the_contract(data, graph):
    names = sorted(graph)
    order = data.draw(st.permutations(names))
    concurrent = data.draw(st.sampled_from([1, 1, 2]))
    arms = {n: data.draw(st.sampled_from([1, 2])) if concurrent > 1 else 1 for n in names}
    run = Run(graph, order, arms)
    kids = [
        Scripted(n, data.draw(st.integers(1, 3)), data.draw(st.lists(st.sampled_from(OUTCOMES), max_size=4)), run)
        for n in names
    ]
    tick = {"now": 0}
    co_worker = data.draw(st.dictionaries(st.sampled_from(names), st.integers(1, 30), max_size=2))  # child -> tick done
    preempt = set(data.draw(st.lists(st.integers(1, 30), max_size=3)))
    sel = AdmissibleSubtaskSelector(
        "task", graph, kids, order=order, retries=3, max_deferrals=data.draw(st.integers(0, 3)),
        max_concurrent=concurrent, arms=2, arms_needed=arms, retry_delay=data.draw(st.sampled_from([0, 1, 2, None])),
        clock=lambda: tick["now"], done_when={n: (lambda n=n: run.state[n]) for n in names},
    )
    run.sel = sel
    for now in range(1, 400):
        tick["now"] = run.now = now
        for n, when in co_worker.items():
            if when == now:
                run.state[n] = True  # a person puts it where it belongs
        if now in preempt and sel.status == Status.RUNNING:
            sel.stop(Status.INVALID)  # a higher-priority branch takes over for this tick
            assert sel.running == () and all(k.status == Status.INVALID for k in kids)
            continue
        sel.tick_once()
        run.check_arms()
        if sel.status != Status.RUNNING:
            break
    assert sel.status in (Status.SUCCESS, Status.FAILURE), f"the run did not end: {sel.feedback_message}; {sel.history[-3:]}; {list(graph.edges)}"
    pending = [n for n in names if n not in sel.done]
    if sel.status == Status.SUCCESS:
        assert pending == [] and set(sel.done) == set(names)
    else:
        assert pending and sel.feedback_message.startswith("deadlock: ")
        for n in pending:
            assert f"{n} failed " in sel.feedback_message or f"{n} waits for " in sel.feedback_message, (n, sel.feedback_message)
    assert not set(sel.skipped) & {a.child for a in sel.history if a.status == "success"}
    for n, when in co_worker.items():  # once a person did it, the robot never starts it
        assert all(at < when for at, m in run.starts if m == n), (n, when, run.starts)
    spent = {n: sum(1 for a in sel.history if a.child == n and a.status in ("success", "failure")) for n in names}
    assert {n: k for n, k in spent.items() if k} == sel.attempts
    assert all(k <= 3 for k in sel.attempts.values())
    assert all(v <= sel.max_deferrals for v in sel.deferrals.values())
