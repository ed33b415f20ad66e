"""Tick cost of the AdmissibleSubtaskSelector against a plain py_trees memory Selector over the same children.

Each child runs ``k`` ticks. The plain Selector's children fail after ``k`` ticks (so it moves on
through all of them, one after the other); the admissible selector's children succeed after ``k`` ticks
under a random sparse precedence DAG (each subtask waits for up to two earlier ones). Both runs tick the
children the same number of times; the figure is the mean wall time per tree tick, best of several
runs, and the ratio of the two (the admissible selector's includes its typed history and its blackboard
records). Targets (issue 9): with ``k = 10`` (a skill runs for many ticks; the selector chooses once per
subtask) at most 1.2x; with ``k = 1`` and 100 children (all finish in one tick: 100 choices in one
tick, the case where a choice that scanned every child cost 7-10x) at most 2x. Ten children finishing
in one tick are reported for information: the run's fixed cost (entering, publishing, finishing)
dominates there.
"""

from __future__ import annotations

import random
import time

import networkx as nx
import py_trees
from py_trees.common import Status

from benchmarks import Row
from bt_nodes import AdmissibleSubtaskSelector
from ttm.structure import Subtask, TaskStructure


class _Work(py_trees.behaviour.Behaviour):
    """RUNNING for ``ticks - 1`` ticks, then ``outcome``."""

    def __init__(self, name: str, ticks: int, outcome: Status):
        super().__init__(name=name)
        self.ticks, self.outcome, self.left = ticks, outcome, 0

    def initialise(self) -> None:
        self.left = self.ticks

    def update(self) -> Status:
        self.left -= 1
        return Status.RUNNING if self.left > 0 else self.outcome


def _structure(n: int, seed: int = 0) -> TaskStructure:
    rng = random.Random(seed)
    names = [f"s{i}" for i in range(n)]
    subtasks = tuple(Subtask(id=f"S{i + 1}", name=name, actions=(), threads=(), kind="unimanual") for i, name in enumerate(names))
    edges = {(f"S{j + 1}", f"S{i + 1}") for i in range(1, n) for j in rng.sample(range(i), min(i, 2))}
    g = nx.transitive_reduction(nx.DiGraph(edges)) if edges else nx.DiGraph()
    return TaskStructure(subtasks=subtasks, precedence=tuple(sorted(g.edges)))


def _run(root: py_trees.behaviour.Behaviour) -> tuple[float, int]:
    ticks = 0
    start = time.perf_counter()
    while True:
        root.tick_once()
        ticks += 1
        if root.status != Status.RUNNING:
            return time.perf_counter() - start, ticks


def _per_tick(make, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        seconds, ticks = _run(make())
        best = min(best, seconds / ticks)
    return best


def measure(n: int, k: int, repeats: int) -> tuple[float, float, float]:
    """Seconds per tick: plain Selector, admissible selector over a TaskStructure, and over a DiGraph."""
    structure = _structure(n)
    graph = structure.precedence_graph(names=True)
    names = [s.name for s in structure.subtasks]

    def plain():
        return py_trees.composites.Selector("plain", memory=True, children=[_Work(x, k, Status.FAILURE) for x in names])

    def admissible(constraints):
        return lambda: AdmissibleSubtaskSelector("admissible", constraints, [_Work(x, k, Status.SUCCESS) for x in names])

    return (
        _per_tick(plain, repeats),
        _per_tick(admissible(structure), repeats),
        _per_tick(admissible(graph), repeats),
    )


def run(quick: bool) -> list[Row]:
    py_trees.blackboard.Blackboard.clear()
    repeats = 3 if quick else 7
    rows = []
    for n in (10, 100):
        for k in (10, 1):
            plain, structure, graph = measure(n, k, repeats)
            bound = 1.2 if k == 10 else 2.0 if n == 100 else None
            for what, value in (("TaskStructure", structure), ("DiGraph", graph)):
                ratio = value / plain
                rows.append(Row(
                    name=f"{n} children, {k} tick{'s' if k > 1 else ''}/subtask, {what}",
                    value=f"{value * 1e6:.1f} vs {plain * 1e6:.1f} us = {ratio:.2f}x",
                    target=f"<= {bound:g}x plain Selector" if bound else "(information)",
                    met=(ratio <= bound) if bound else None,
                ))
    py_trees.blackboard.Blackboard.clear()
    return rows
