"""The temporal network of a subtask: its threads (``meets`` chains), the simple temporal network of its
interval endpoints (checked by all-pairs shortest paths) and endpoint times sampled from it.
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, Sequence

import networkx as nx
import numpy as np

from ttm.allen import Relation
from ttm.errors import SpecError

if TYPE_CHECKING:
    from ttm.synthetic.spec import SubtaskSpec, TaskSpec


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
