"""Step 4 of inference: subtasks are the components of the fixed relations, split along a shared hub thread."""

from __future__ import annotations

from collections import Counter
from typing import Mapping

import networkx as nx

from ttm.allen import Relation
from ttm.trace import FixedRelations, Pair, Precedences, Subtasks, Threads


def split_subtasks(pre: Precedences, threads: Threads, fixed: FixedRelations) -> Subtasks:
    """Step 4: subtasks are the components of the fixed relations, split along a shared hub thread.

    A component of more than two threads is split along its hub, the thread most others relate to:
    every connected part of the other threads becomes a subtask, and each part is split again the same
    way. What cannot be split (no hub separates the others) stays one ``multimanual`` subtask.

    Shared actions: only a hub action that spans the others, hold-like, is copied into every part it
    spans: it contains, is started by or finished by actions of two or more parts (or equals them when
    it is a thread on its own, a lone hold). A ``hold bowl`` during three pours is held in each pouring
    subtask. A lone hub action that recurs (shown about once per part it relates to: at least 1.5
    segment pairs per demonstration with each partner) is copied into each of those parts too: the
    paper's split "along a common action which occurred several times". The hub's sequential actions (``lift -> pour -> place cuttingboard``) are executed once:
    they go to exactly one part, the one they are fixed to most strongly (the most fixed relations;
    ties to the part with the first thread), so no sequential action is in two subtasks.
    """
    net = fixed.network
    g = nx.Graph()
    g.add_nodes_from(range(len(net.component)))
    g.add_edges_from(net.fixed)
    members, threads_of = [], []
    for comp in nx.connected_components(g):
        heads = sorted(i for i in comp if i not in threads.predecessor)
        for part, part_threads in _split(pre, comp, [list(threads.thread(h)) for h in heads], net.fixed):
            members.append(frozenset(part))
            threads_of.append(tuple(tuple(t) for t in part_threads))
    return Subtasks(tuple(members), tuple(threads_of))


_LIES_WITHIN = frozenset({Relation.CONTAINS, Relation.STARTED_BY, Relation.FINISHED_BY})
"""``h r x`` with r in this set: x lies within h, so h spans x (a hold during a pour)."""
_RECURS = 1.5
"""A lone hub action observed at least this often per demonstration with each partner (pairs of segments
over demonstrations showing both) recurs: it is shown about once per subtask, as the paper's "common
action which occurred several times in demonstrations"."""


def _relation(fixed: Mapping[Pair, Relation], i: int, j: int) -> Relation | None:
    r = fixed.get((min(i, j), max(i, j)))
    return r if r is None or i < j else r.inverse


def _split(pre: Precedences, comp: set[int], threads: list[list[int]], fixed: Mapping[Pair, Relation]
           ) -> list[tuple[set[int], list[list[int]]]]:
    """Split a component of more than two threads along its hub: the thread most others relate to.

    The other threads fall into parts (connected without the hub); each part is split again the same
    way. Which hub actions are copied into several parts and which go to one is
    :func:`split_subtasks`' rule.
    """
    if len(threads) <= 2:
        return [(comp, threads)]
    where = {i: t for t, thread in enumerate(threads) for i in thread}
    tg = nx.Graph()
    tg.add_nodes_from(range(len(threads)))
    for i, j in fixed:
        if i in where and j in where and where[i] != where[j]:
            w = tg.get_edge_data(where[i], where[j], {"weight": 0})["weight"]
            tg.add_edge(where[i], where[j], weight=w + 1)
    hub = max(tg.nodes, key=lambda t: (tg.degree(t), tg.degree(t, weight="weight"), -t))
    parts = sorted(nx.connected_components(tg.subgraph(n for n in tg.nodes if n != hub)), key=min)
    if len(parts) <= 1:
        return [(comp, threads)]  # no shared action to split along: a genuinely multimanual subtask
    hub_thread = threads[hub]
    part_of = {i: p for p, part in enumerate(parts) for t in part for i in threads[t]}
    lone = len(hub_thread) == 1
    spans = {}
    for h in hub_thread:
        related = {x: r for x in part_of if (r := _relation(fixed, h, x)) is not None}
        spans[h] = {part_of[x] for x, r in related.items() if r in _LIES_WITHIN or (lone and r is Relation.EQUALS)}
        if lone and related and min(pre.frequencies[h, x].sum() / pre.together[h, x] for x in related) >= _RECURS:
            spans[h] |= {part_of[x] for x in related}  # a lone action shown once per part it relates to
    shared = {h for h, ps in spans.items() if len(ps) >= 2}
    sequential = [h for h in hub_thread if h not in shared]
    strength = Counter(part_of[x] for h in sequential for x in part_of if _relation(fixed, h, x) is not None)
    home = min(range(len(parts)), key=lambda p: (-strength[p], p))
    out = []
    for p, part in enumerate(parts):
        received = {h for h in shared if p in spans[h]} | (set(sequential) if p == home else set())
        sub_threads = _runs(hub_thread, received) + [threads[t] for t in sorted(part)]
        out.extend(_split(pre, {i for t in sub_threads for i in t}, sub_threads, fixed))
    return out


def _runs(thread: list[int], keep: set[int]) -> list[list[int]]:
    """The maximal runs of consecutive actions of ``thread`` that are in ``keep`` (each a thread)."""
    runs, run = [], []
    for i in thread:
        if i in keep:
            run.append(i)
        elif run:
            runs, run = runs + [run], []
    return runs + [run] if run else runs
