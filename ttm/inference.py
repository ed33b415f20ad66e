"""Inference of subtasks and their temporal constraints from a temporal task model (paper, Section IV-D).

The paper's five steps (its Fig. 2) are five plain functions over frozen inputs, each returning a frozen
result, networkx style; the model is never changed:

1. :func:`remove_contradictions` -> :class:`Precedences`: a pair observed mostly as precedence
   (before/meets and their inverses) whose minority direction reaches ``contradiction`` of its precedence
   observations is unordered (a pair predominantly concurrent in the demonstrations showing both is not
   a precedence pair);
2. :func:`execution_threads` -> :class:`Threads`: chains of predominant ``meets`` between actions on the
   same object (or both without an object);
3. :func:`fix_concurrency` -> :class:`FixedRelations`: ``equals``, then ``starts``/``finishes``, then
   ``during``/``overlaps`` (with their inverses), each fixed only when it keeps the fixed network path
   consistent (:mod:`ttm.consistency`);
4. :func:`split_subtasks` -> :class:`Subtasks`: the weakly connected components of the fixed relations;
   a component with more than two threads collapsed at a shared action and is split along it;
5. :func:`order_subtasks` -> :class:`SubtaskOrder`: A before B when every action pair across them is
   predominantly before.

:func:`infer` chains them and returns the :class:`~ttm.structure.TaskStructure`; :func:`infer_with_trace`
also returns the :class:`InferenceTrace` of every step's result, which :func:`explain` reads.

"Predominantly" is measured against the weight of the demonstrations that show both actions, not against
all observations of the pair, so that an action that recurs (one ``hold bowl`` per pouring subtask) keeps
its concurrency with each partner instead of being drowned by its before/after with the other
occurrences. Pairs that involve an action shared by several subtasks carry pooled relations and are left
out of step 5.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, fields
from types import MappingProxyType
from typing import Mapping

import networkx as nx
import numpy as np

from ttm.allen import RELATIONS, Relation
from ttm.consistency import ALL, path_consistent
from ttm.demonstration import split_action
from ttm.errors import InputError
from ttm.model import ModelArrays, TemporalTaskModel
from ttm.structure import FixedRelation, Subtask, TaskStructure, subtask_kind
from ttm.trace import (
    ComponentTrace, FixedRelations, InferenceTrace, Network, Pair, Precedences, SubtaskOrder, Subtasks, Threads,
    explanation,
)

B, M, MB = Relation.BEFORE.index, Relation.MEETS.index, Relation.MET_BY.index
CONCURRENCY_GROUPS: tuple[tuple[Relation, ...], ...] = (
    (Relation.EQUALS,),
    (Relation.STARTS, Relation.FINISHES, Relation.STARTED_BY, Relation.FINISHED_BY),
    (Relation.DURING, Relation.OVERLAPS, Relation.CONTAINS, Relation.OVERLAPPED_BY),
)
"""Step 3 fixes these groups in this order: tighter coupling first (equals over starts)."""
_CONCURRENT = np.array([r.index for group in CONCURRENCY_GROUPS for r in group])



@dataclass(frozen=True)
class InferenceParams:
    """Thresholds of inference; the defaults reproduce the paper's outcomes (clean-up, Table V, Fig. 3/4).

    Attributes:
        support: the least share of the demonstrations' weight an action must appear in; rarer actions
            (mislabelled or incidental segments) are left out and reported in ``left_out``.
        precedence_share: a pair is "observed mostly as precedence" when before/meets/after/met_by make
            at least this share of its observations (step 1).
        contradiction: the minority direction's share of a precedence pair's observations from which the
            precedence is contradictory and removed (step 1). Design premise: a pair reversed in 20% or
            more of the demonstrations that show it is unordered, 5% or less is human error. 0.11 is the
            share above which k reversals in n are more likely under a 20% reversal rate than under a 5%
            error rate (binomial likelihood ratio: ln(0.95/0.8) / ln(0.2*0.95 / (0.05*0.8)) = 0.110).
            Table V's milk vs banana (27% reversed) is removed; one reversal in ten is kept.
        dominance: a relation is predominant when it holds in more than this share of the weight of the
            demonstrations that show both actions (threads, step 2; concurrency, step 3; before, step 5).
    """

    support: float = 0.1
    precedence_share: float = 0.5
    contradiction: float = 0.11
    dominance: float = 0.5

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v <= 1.0:
                raise InputError(f"inference parameter {f.name} must be a number in [0, 1], got {v!r}")


# -------------------------------------------------------------------------------------------- steps


def remove_contradictions(arrays: ModelArrays, params: InferenceParams = InferenceParams()) -> Precedences:
    """Step 1: keep the supported actions and remove contradictory precedences.

    A recurring action is concurrent with each partner once per demonstration and before/after it
    otherwise: such a pair is concurrent, not a contradictory precedence.
    """
    a, p = arrays, params
    support = np.diag(a.together) if a.actions else np.zeros(0)
    # "less than 10% is left out": an action at exactly the threshold stays (a tolerance for float sums)
    keep = (support > 0) & (support >= p.support * a.total_weight * (1 - 1e-9))
    left_out = tuple(
        (name, f"appears in {support[i] / a.total_weight:.0%} of the demonstrations' weight "
               f"(support threshold {p.support:.0%})" if a.total_weight > 0 else "no demonstrations")
        for i, name in enumerate(a.actions) if not keep[i]
    )
    order = sorted(np.flatnonzero(keep), key=lambda i: a.actions[i])
    names = tuple(a.actions[i] for i in order)
    if order == list(range(len(a.actions))):  # already in name order (a model's components are)
        f, together, first = a.frequencies.view(), a.together.view(), a.first_before.astype(float)
    else:
        ix = np.ix_(order, order)
        f, together, first = a.frequencies[ix], a.together[ix], a.first_before[ix].astype(float)
    prec = f[:, :, B] + f[:, :, M]
    both = prec + prec.T
    minority = np.divide(np.minimum(prec, prec.T), both, out=np.zeros_like(both), where=both > 0)
    total = f.sum(axis=2)
    # Dividing by the positive ``together`` keeps the order of a pair's relations, so the predominant
    # concurrent relation (the first of the largest, as argmax) is found on the frequencies, and only for
    # the pairs observed concurrent at all (the others would take the first relation at share 0).
    most = np.maximum.reduce([f[:, :, r] for r in _CONCURRENT])
    best = np.full(most.shape, _CONCURRENT[0])
    ci, cj = np.nonzero(most > 0)
    best[ci, cj] = _CONCURRENT[np.argmax(f[ci, cj][:, _CONCURRENT], axis=1)]
    shown = together > 0
    concurrent_share = np.divide(most, together, out=np.zeros_like(together), where=shown)
    mostly = (both > 0) & (both >= p.precedence_share * total) & ~(concurrent_share > p.dominance)
    return Precedences(
        actions=names,
        objects=tuple(split_action(n)[1] for n in names),
        left_out=left_out,
        forbidden=a.forbidden,
        frequencies=f,
        together=together,
        first_before=first,
        precedes=prec,
        precedence_share=np.divide(prec, total, out=np.zeros_like(total), where=total > 0),
        meets_share=np.divide(f[:, :, M], together, out=np.zeros_like(together), where=shown),
        concurrent=best,
        concurrent_share=concurrent_share,
        mostly=mostly,
        removed=mostly & (minority >= p.contradiction),
    )


def execution_threads(pre: Precedences, params: InferenceParams = InferenceParams()) -> Threads:
    """Step 2: chain predominant ``meets`` between actions on the same object into threads.

    Actions without an object (verb-only labels, as in the official bimacs ground truth) count as
    handling the same, unknown object: the thread then rests on meets alone. The strongest ``meets``
    are chained first; a thread is a path (one successor, one predecessor, no cycle).
    """
    codes = {o: k for k, o in enumerate(sorted({o or "" for o in pre.objects}))}
    obj = np.array([codes[o or ""] for o in pre.objects], dtype=np.int64)
    same = obj[:, None] == obj[None, :]
    f, meets = pre.frequencies, pre.meets_share
    cand = same & (meets > params.dominance) & (f[:, :, M] > f[:, :, MB]) & ~pre.removed
    succ: dict[int, int] = {}
    pred: dict[int, int] = {}
    network = _Fixer(len(pre.actions))
    for i, j in sorted(zip(*np.nonzero(cand)), key=lambda e: (-meets[e], e)):
        i, j = int(i), int(j)
        if i in succ or j in pred or _last(succ, j) == i:
            continue
        succ[i], pred[j] = j, i
        network.fix(i, j, Relation.MEETS)  # a chain of meets is always consistent
    return Threads(MappingProxyType(succ), MappingProxyType(pred), network.freeze())


def fix_concurrency(pre: Precedences, threads: Threads, params: InferenceParams = InferenceParams()) -> FixedRelations:
    """Step 3: fix each pair's predominant concurrent relation, tightest group first, strongest first.

    A relation is fixed only if the networks of the components it joins stay path consistent with what
    was fixed before (incremental PC-2); otherwise it is ``discarded``.
    """
    best, share = pre.concurrent, pre.concurrent_share
    network = _Fixer.thaw(threads.network)
    cand = np.triu(share > params.dominance, 1) & ~pre.removed
    ci, cj = np.nonzero(cand)
    discarded = []
    for group in CONCURRENCY_GROUPS:
        wanted = np.isin(best[ci, cj], [r.index for r in group])
        pairs = [(int(i), int(j)) for i, j in zip(ci[wanted], cj[wanted]) if (i, j) not in network.fixed]
        for i, j in sorted(pairs, key=lambda e: (-share[e], e)):
            r = RELATIONS[best[i, j]]
            if not network.fix(i, j, r):
                discarded.append((i, r, j))
    return FixedRelations(network.freeze(), tuple(discarded))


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
    reduced = order & ~((order.astype(int) @ closure.astype(int)) > 0)  # no edge implied by a longer path
    score = (strength - strength.T).sum(axis=1)
    return SubtaskOrder(order, reduced, score, _demonstrated_order([(pre, members, order, score, range(len(members)))])[1])


# -------------------------------------------------------------------------------------------- chaining


def infer(model: TemporalTaskModel | ModelArrays, params: InferenceParams | None = None, **overrides: float) -> TaskStructure:
    """Subtasks and their intra- and inter-subtask temporal constraints, by the paper's five steps.

    Args:
        model: a model (or a snapshot of one); it is not changed.
        params: the thresholds (defaults when omitted).
        **overrides: overrides of :class:`InferenceParams` fields (``infer(model, support=0.2)``).

    Raises:
        InputError: for an unknown parameter or a value out of range.
    """
    return infer_with_trace(model, params, **overrides)[0]


def infer_with_trace(
    model: TemporalTaskModel | ModelArrays, params: InferenceParams | None = None, **overrides: float
) -> tuple[TaskStructure, InferenceTrace]:
    """:func:`infer`, and the :class:`InferenceTrace` of every step's result (for :func:`explain`).

    A model runs the five steps once per group of actions shown together (its :meth:`components`), so
    memory and time follow those groups; a snapshot (:class:`ModelArrays`) runs them once over it all.
    """
    p = _params(params, overrides)
    blocks = model.components() if isinstance(model, TemporalTaskModel) else (model,)
    parts = []
    for arrays in blocks:
        pre = remove_contradictions(arrays, p)
        threads = execution_threads(pre, p)
        fixed = fix_concurrency(pre, threads, p)
        subtasks = split_subtasks(pre, threads, fixed)
        parts.append(ComponentTrace(pre, threads, fixed, subtasks, order_subtasks(pre, subtasks, p)))
    position = {a: k for k, a in enumerate(model.actions)}
    structure = _structure(parts, position)
    return structure, InferenceTrace(p, tuple(parts), structure)


def explain(source: InferenceTrace | TemporalTaskModel | ModelArrays, a: str, b: str, **params: float) -> str:
    """Why inference relates actions ``a`` and ``b`` as it does: their frequencies and each step's verdict.

    For debugging a model ("why is there no order between these two?"); the text is for people, its
    wording may change. It names the model's ``forbid`` rules that decided the pair.

    Args:
        source: the trace of a run (:func:`infer_with_trace`), or a model to run inference on.
        **params: overrides of :class:`InferenceParams`, only with a model.

    Raises:
        InputError: for an action the model does not have, or a bad parameter.
    """
    if isinstance(source, InferenceTrace):
        if params:
            raise InputError("explain: parameters belong to the inference run; the trace has its own")
        trace = source
    else:
        trace = infer_with_trace(source, **params)[1]
    return explanation(trace, a, b)


def _params(params: InferenceParams | None, overrides: dict[str, float]) -> InferenceParams:
    unknown = set(overrides) - {f.name for f in fields(InferenceParams)}
    if unknown:
        valid = ", ".join(f.name for f in fields(InferenceParams))
        raise InputError(f"unknown inference parameter(s) {', '.join(sorted(unknown))} (valid: {valid})")
    base = params if params is not None else InferenceParams()
    return InferenceParams(**{**{f.name: getattr(base, f.name) for f in fields(InferenceParams)}, **overrides})


# -------------------------------------------------------------------------------------------- helpers


class _Fixer:
    """Steps 2 and 3's working copy of a :class:`Network`: fix a relation if it stays path consistent."""

    def __init__(self, n: int):
        self.fixed: dict[Pair, Relation] = {}
        self.group = list(range(n))
        self.members: dict[int, set[int]] = {k: {k} for k in range(n)}
        self.networks: dict[int, dict[Pair, int]] = {k: {} for k in range(n)}

    @classmethod
    def thaw(cls, network: Network) -> "_Fixer":
        fixer = cls(0)
        fixer.fixed = dict(network.fixed)
        fixer.group = list(network.component)
        fixer.members = {}
        for i, k in enumerate(fixer.group):
            fixer.members.setdefault(k, set()).add(i)
        fixer.networks = {k: dict(c) for k, c in network.constraints.items()}
        return fixer

    def freeze(self) -> Network:
        return Network(
            MappingProxyType(dict(self.fixed)), tuple(self.group),
            MappingProxyType({k: MappingProxyType(dict(c)) for k, c in self.networks.items()}),
        )

    def fix(self, i: int, j: int, r: Relation) -> bool:
        """Fix ``i r j`` if the fixed network of the two components stays path consistent.

        The networks kept are path consistent already, so only what follows from the new pair needs
        propagating (incremental PC-2).
        """
        a, b = self.group[i], self.group[j]
        network = self.networks[a] if a == b else {**self.networks[a], **self.networks[b]}
        allowed = network.get((i, j), ALL) & 1 << r.index
        if not allowed:
            return False  # already ruled out by what was fixed before
        tightened = path_consistent(self.members[a] | self.members[b], {**network, (i, j): allowed}, changed=[(i, j)])
        if tightened is None:
            return False
        if a != b:
            keep, gone = (a, b) if len(self.members[a]) >= len(self.members[b]) else (b, a)
            for k in self.members[gone]:
                self.group[k] = keep
            self.members[keep] |= self.members.pop(gone)
            del self.networks[gone]
            a = keep
        self.networks[a] = tightened
        self.fixed[min(i, j), max(i, j)] = r if i < j else r.inverse
        return True


def _last(succ: Mapping[int, int], i: int) -> int:
    """The last action of the thread that continues from ``i`` (closing i -> j makes a cycle when it is i)."""
    while i in succ:
        i = succ[i]
    return i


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


def _demonstrated_order(parts) -> tuple[list[tuple[int, int]], tuple[int, ...]]:
    """A topological order of the precedence, preferring the order most often demonstrated.

    Args:
        parts: ``(precedences, members, before, score, rank)`` per component; subtasks are numbered
            across them by ``rank`` (the first action of their component of fixed relations: the order
            of one run over all actions), which ties in the order most often demonstrated follow.

    Returns:
        ``(component, subtask)`` for every subtask in that numbering, and the order as indices into it.
    """
    nodes, key, g = [], {}, nx.DiGraph()
    for c, (*_, rank) in enumerate(parts):
        nodes += [(rank[k], (c, k)) for k in range(len(rank))]
    nodes.sort(key=lambda e: e[0])  # stable: the split parts of a component stay in their order
    number = {ck: x for x, (_, ck) in enumerate(nodes)}
    g.add_nodes_from(range(len(nodes)))
    for c, (pre, members, before, score, _) in enumerate(parts):
        for k, m in enumerate(members):
            key[number[c, k]] = (-score[k], min(pre.actions[i] for i in m))
        g.add_edges_from((number[c, a], number[c, b]) for a, b in zip(*np.nonzero(before)))
    return [ck for _, ck in nodes], tuple(nx.lexicographical_topological_sort(g, key=lambda x: key[x]))


def _closure(order: np.ndarray) -> np.ndarray:
    reach = order.copy()
    while True:
        nxt = reach | ((reach.astype(int) @ reach.astype(int)) > 0)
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


# -------------------------------------------------------------------------------------------- result


def _structure(parts: list[ComponentTrace], position: Mapping[str, int]) -> TaskStructure:
    """The task structure of all components: subtasks numbered in the most often demonstrated order."""
    left_out = tuple(sorted((x for c in parts for x in c.precedences.left_out), key=lambda x: position[x[0]]))
    if not any(c.precedences.actions for c in parts):
        return TaskStructure(subtasks=(), left_out=left_out)
    if len(parts) == 1:  # step 5 has sequenced them already
        numbering, sequence = [(0, k) for k in range(len(parts[0].subtasks.members))], parts[0].order.sequence
    else:
        ranks = []
        for c in parts:
            label, first = c.fixed.network.component, {}
            for i, k in enumerate(label):
                first.setdefault(k, c.precedences.actions[i])  # actions are sorted: the first is the least
            ranks.append([first[label[min(m)]] for m in c.subtasks.members])
        numbering, sequence = _demonstrated_order(
            [(c.precedences, c.subtasks.members, c.order.before, c.order.score, rank) for c, rank in zip(parts, ranks)]
        )
    ids = {numbering[x]: f"S{pos + 1}" for pos, x in enumerate(sequence)}
    counts = [Counter(i for m in c.subtasks.members for i in m) for c in parts]
    names = _unique_names([_name(parts[c].precedences, parts[c].subtasks.members[k], counts[c])
                           for c, k in (numbering[x] for x in sequence)])
    relations = [_relations_by_component(c) for c in parts]
    subtasks = [_subtask(parts[c], k, ids[c, k], name, relations[c])
                for (c, k), name in zip((numbering[x] for x in sequence), names)]
    precedence = tuple(sorted(
        (ids[c, a], ids[c, b]) for c, part in enumerate(parts) for a, b in zip(*np.nonzero(part.order.reduced))
    ))
    removed = tuple(sorted(pair for c in parts for pair in c.precedences.removed_pairs())) if len(parts) > 1 else (
        parts[0].precedences.removed_pairs())  # one part's pairs are sorted already
    return TaskStructure(tuple(subtasks), precedence, left_out, removed)


def _relations_by_component(part: ComponentTrace) -> dict[int, list[tuple[Pair, Relation]]]:
    """The fixed relations of each component of fixed relations (a subtask's lie in one)."""
    out: dict[int, list[tuple[Pair, Relation]]] = {}
    for (i, j), r in part.fixed.network.fixed.items():
        out.setdefault(part.fixed.network.component[i], []).append(((i, j), r))
    return out


def _subtask(part: ComponentTrace, k: int, sid: str, name: str, relations: dict[int, list]) -> Subtask:
    pre, m = part.precedences, part.subtasks.members[k]
    rels = sorted(
        (FixedRelation(pre.actions[i], r, pre.actions[j]).basic()
         for (i, j), r in relations.get(part.fixed.network.component[min(m)], ()) if i in m and j in m),
        key=lambda f: (f.source, f.target),
    )
    named = sorted((tuple(pre.actions[i] for i in t) for t in part.subtasks.threads[k]), key=lambda t: (-len(t), t))
    return Subtask(sid, name, tuple(sorted(pre.actions[i] for i in m)), tuple(named), subtask_kind(len(named)), tuple(rels))


def _name(pre: Precedences, m: frozenset[int], counts: Counter[int]) -> str:
    own = [i for i in m if counts[i] == 1] or list(m)
    objects = Counter(pre.objects[i] for i in own if pre.objects[i])
    if objects:
        return min(objects, key=lambda o: (-objects[o], o))
    return min(split_action(pre.actions[i])[0] for i in own)


def _unique_names(names: list[str]) -> list[str]:
    seen: Counter[str] = Counter()
    out = []
    for n in names:
        seen[n] += 1
        out.append(n if seen[n] == 1 else f"{n}_{seen[n]}")
    return out
