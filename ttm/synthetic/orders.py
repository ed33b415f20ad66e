"""The admissible subtask orders and hand assignments of a task spec."""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

import networkx as nx

from ttm.synthetic.network import _duration_variants, _network, _precedence_graph, _threads

if TYPE_CHECKING:
    from ttm.synthetic.spec import TaskSpec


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
