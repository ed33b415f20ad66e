"""Step 5 of inference: the order between subtasks, and the most often demonstrated sequence that respects it."""

from __future__ import annotations

import heapq
from collections import Counter

import networkx as nx
import numpy as np

from ttm.inference.params import InferenceParams
from ttm.trace import Precedences, SubtaskOrder, Subtasks


def order_subtasks(pre: Precedences, subtasks: Subtasks, params: InferenceParams = InferenceParams()) -> SubtaskOrder:
    """Step 5: A before B when every action pair across them is predominantly before.

    An action shared by several subtasks carries pooled relations and does not count; a subtask made only
    of shared actions is unordered. A cycle (inconsistent data) is broken at the least demonstrated edge,
    and the subtasks are sequenced in the most often demonstrated order that respects the result.
    """
    members = subtasks.members
    counts = Counter(i for m in members for i in m)
    own = [sorted(i for i in m if counts[i] == 1) for m in members]
    before = ~pre.removed & (pre.precedence_share > params.dominance) & (pre.precedes > pre.precedes.T)
    has_own = np.array([bool(o) for o in own], dtype=bool)
    bad = _block_sums((~before).astype(np.int64), own)
    order = has_own[:, None] & has_own[None, :] & (bad == 0)
    np.fill_diagonal(order, False)
    strength = _order_strength(pre, members)
    order, closure = _acyclic(order, strength)
    reduced = order & ~(_paths(order, closure) > 0)  # no edge implied by a longer path
    score = (strength - strength.T).sum(axis=1)
    return SubtaskOrder(order, reduced, score, demonstrated_order([(pre, members, order, score, range(len(members)))])[1])


def _order_strength(pre: Precedences, members: tuple[frozenset[int], ...]) -> np.ndarray:
    """How often (unweighted count of demonstrations) subtask a came first, relative to b, per action pair.

    A matrix product, as before inference became step functions: its rounding breaks exact ties of the
    demonstrated order, so the same product keeps the structures of earlier versions bit for bit.
    """
    own = np.zeros((len(members), len(pre.actions)))
    for k, m in enumerate(members):
        own[k, list(m)] = 1.0 / len(m)
    return own @ pre.first_before @ own.T


def _block_sums(x: np.ndarray, groups: list[list[int]]) -> np.ndarray:
    """(g, g) integer sums of ``x`` over the rows of group a and the columns of group b (exact; no BLAS,
    whose threads only cost time on matrices this small)."""
    out = np.zeros((len(groups), len(groups)), dtype=x.dtype)
    full = [k for k, g in enumerate(groups) if g]
    if full:
        idx = np.concatenate([groups[k] for k in full])
        starts = np.cumsum([0] + [len(groups[k]) for k in full[:-1]])
        rows = np.add.reduceat(x[idx], starts, axis=0)
        out[np.ix_(full, full)] = np.add.reduceat(rows[:, idx], starts, axis=1)
    return out


def demonstrated_order(parts) -> tuple[list[tuple[int, int]], tuple[int, ...]]:
    """A topological order of the precedence, preferring the order most often demonstrated.

    Args:
        parts: ``(precedences, members, before, score, rank)`` per component; subtasks are numbered
            across them by ``rank`` (the first action of their component of fixed relations: the order
            of one run over all actions), which ties in the order most often demonstrated follow.

    Returns:
        ``(component, subtask)`` for every subtask in that numbering, and the order as indices into it.
    """
    nodes = []
    for c, (*_, rank) in enumerate(parts):
        nodes += [(rank[k], (c, k)) for k in range(len(rank))]
    nodes.sort(key=lambda e: e[0])  # stable: the split parts of a component stay in their order
    number = {ck: x for x, (_, ck) in enumerate(nodes)}
    key: list = [None] * len(nodes)
    succ: list[list[int]] = [[] for _ in nodes]
    waiting = [0] * len(nodes)
    for c, (pre, members, before, score, _) in enumerate(parts):
        for k, m in enumerate(members):
            key[number[c, k]] = (-score[k], min(pre.actions[i] for i in m))
        for a, b in zip(*np.nonzero(before)):
            succ[number[c, a]].append(number[c, b])
            waiting[number[c, b]] += 1
    # networkx's lexicographical_topological_sort by (key, number), without building a graph: the least
    # (key, number) of the subtasks whose predecessors are all placed comes next
    ready = [(key[x], x) for x in range(len(nodes)) if not waiting[x]]
    heapq.heapify(ready)
    sequence = []
    while ready:
        x = heapq.heappop(ready)[1]
        sequence.append(x)
        for y in succ[x]:
            waiting[y] -= 1
            if not waiting[y]:
                heapq.heappush(ready, (key[y], y))
    if len(sequence) < len(nodes):
        raise nx.NetworkXUnfeasible("Graph contains a cycle or graph changed during iteration")
    return [ck for _, ck in nodes], tuple(sequence)


def _paths(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """How many k with a[i, k] and b[k, j], for boolean matrices (a float product: exact for these
    counts, and far faster than numpy's integer product, which has no BLAS)."""
    return a.astype(float) @ b.astype(float)


def _closure(order: np.ndarray) -> np.ndarray:
    reach = order.copy()
    while True:
        nxt = reach | (_paths(reach, reach) > 0)
        if (nxt == reach).all():
            return reach
        reach = nxt


def _acyclic(order: np.ndarray, strength: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The order without cycles, and its transitive closure.

    Cycles come from inconsistent data (each pair seen in other demonstrations); they are broken by
    keeping the most demonstrated edges first.
    """
    closure = _closure(order)
    if not np.diag(closure).any():
        return order, closure
    g = nx.DiGraph()
    g.add_nodes_from(range(order.shape[0]))
    kept = np.zeros_like(order)
    for a, b in sorted(zip(*np.nonzero(order)), key=lambda e: (-(strength[e] - strength[e[::-1]]), e)):
        if not nx.has_path(g, b, a):
            g.add_edge(a, b)
            kept[a, b] = True
    return kept, _closure(kept)
