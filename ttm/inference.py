"""Inference of subtasks and their temporal constraints from a temporal task model (paper, Section IV-D).

The five steps run on a snapshot of the model (the model is never changed):

1. remove contradictory precedences: a pair observed mostly as precedence (before/meets and their
   inverses) whose minority direction reaches ``contradiction`` of its precedence observations is
   unordered (a pair predominantly concurrent in the demonstrations showing both is not a precedence
   pair);
2. execution threads: chains of predominant ``meets`` between actions on the same object (or both
   without an object);
3. concurrency: ``equals``, then ``starts``/``finishes``, then ``during``/``overlaps`` (with their
   inverses), each fixed only when it keeps the fixed network path consistent (:mod:`ttm.consistency`);
4. subtasks: the weakly connected components of the fixed relations; a component with more than two
   threads collapsed at a shared action and is split along it;
5. subtask order: A before B when every action pair across them is predominantly before.

"Predominantly" is measured against the weight of the demonstrations that show both actions, not against
all observations of the pair, so that an action that recurs (one ``hold bowl`` per pouring subtask) keeps
its concurrency with each partner instead of being drowned by its before/after with the other
occurrences. Pairs that involve an action shared by several subtasks carry pooled relations and are left
out of step 5.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, fields

import networkx as nx
import numpy as np

from ttm.allen import RELATIONS, Relation
from ttm.consistency import ALL, path_consistent
from ttm.demonstration import split_action
from ttm.errors import InputError
from ttm.model import ModelArrays, TemporalTaskModel
from ttm.structure import FixedRelation, Subtask, TaskStructure, subtask_kind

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


def infer(model: TemporalTaskModel | ModelArrays, **params: float) -> TaskStructure:
    """Subtasks and their intra- and inter-subtask temporal constraints, by the paper's five steps.

    Args:
        model: a model (or a snapshot of one); it is not changed.
        **params: overrides of :class:`InferenceParams` fields.

    Raises:
        InputError: for an unknown parameter or a value out of range.
    """
    arrays = model.arrays() if isinstance(model, TemporalTaskModel) else model
    return _Inference(arrays, _params(params)).run()


def explain(model: TemporalTaskModel | ModelArrays, a: str, b: str, **params: float) -> str:
    """Why inference relates actions ``a`` and ``b`` as it does: their frequencies and each step's verdict.

    For debugging a model ("why is there no order between these two?"); the text is for people, its
    wording may change.

    Raises:
        InputError: for an action the model does not have, or a bad parameter.
    """
    p = _params(params)
    arrays = model.arrays() if isinstance(model, TemporalTaskModel) else model
    for name in (a, b):
        if name not in arrays.actions:
            raise InputError(f"unknown action {name!r} (the model has: {', '.join(sorted(arrays.actions))})")
    run = _Inference(arrays, p)
    return run.explain(a, b, run.run())


def _params(params: dict[str, float]) -> InferenceParams:
    unknown = set(params) - {f.name for f in fields(InferenceParams)}
    if unknown:
        valid = ", ".join(f.name for f in fields(InferenceParams))
        raise InputError(f"unknown inference parameter(s) {', '.join(sorted(unknown))} (valid: {valid})")
    return InferenceParams(**params)


class _Inference:
    """The state of one inference run: matrices over the kept actions, and what each step fixed."""

    def __init__(self, a: ModelArrays, p: InferenceParams):
        self.p = p
        support = np.diag(a.together) if a.actions else np.zeros(0)
        # "less than 10% is left out": an action at exactly the threshold stays (a tolerance for float sums)
        keep = (support > 0) & (support >= p.support * a.total_weight * (1 - 1e-9))
        self.left_out = tuple(
            (name, f"appears in {support[i] / a.total_weight:.0%} of the demonstrations' weight "
                   f"(support threshold {p.support:.0%})" if a.total_weight > 0 else "no demonstrations")
            for i, name in enumerate(a.actions) if not keep[i]
        )
        idx = np.flatnonzero(keep)
        order = sorted(idx, key=lambda i: a.actions[i])  # name order makes every tie deterministic
        self.names = [a.actions[i] for i in order]
        ix = np.ix_(order, order)
        self.freq = a.frequencies[ix]
        self.together = a.together[ix]
        self.first = a.first_before[ix].astype(float)
        self.objects = [split_action(n)[1] for n in self.names]
        self.fixed: dict[tuple[int, int], Relation] = {}  # i < j: relation of i to j

    # ---------------------------------------------------------------------------------------- steps

    def remove_contradictions(self) -> None:
        f, p = self.freq, self.p
        total = f.sum(axis=2)
        self.prec = f[:, :, B] + f[:, :, M]  # i precedes j
        both = self.prec + self.prec.T
        minority = np.divide(np.minimum(self.prec, self.prec.T), both, out=np.zeros_like(both), where=both > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            self.share = np.where(self.together[:, :, None] > 0, f / self.together[:, :, None], 0.0)
            self.prec_share = np.where(total > 0, self.prec / total, 0.0)
        # The predominant concurrent relation of each pair (step 3 fixes it). A recurring action is concurrent
        # with each partner once per demonstration and before/after it otherwise: such a pair is concurrent,
        # not a contradictory precedence.
        concurrency = self.share[:, :, _CONCURRENT]
        self.best = _CONCURRENT[np.argmax(concurrency, axis=2)]
        self.best_share = concurrency.max(axis=2)
        concurrent = self.best_share > p.dominance
        self.mostly = (both > 0) & (both >= p.precedence_share * total) & ~concurrent
        self.removed = self.mostly & (minority >= p.contradiction)

    def identify_threads(self) -> None:
        # Actions without an object (verb-only labels, as in the official bimacs ground truth) count as
        # handling the same, unknown object: the thread then rests on meets alone.
        codes = {o: k for k, o in enumerate(sorted({o or "" for o in self.objects}))}
        obj = np.array([codes[o or ""] for o in self.objects])
        same = obj[:, None] == obj[None, :]
        meets = self.share[:, :, M]
        cand = same & (meets > self.p.dominance) & (self.freq[:, :, M] > self.freq[:, :, MB]) & ~self.removed
        self.succ: dict[int, int] = {}
        self.pred: dict[int, int] = {}
        # Components of fixed relations, each with its path-consistent network (derived relations too).
        self.group = list(range(len(self.names)))
        self.members: dict[int, set[int]] = {k: {k} for k in self.group}
        self.networks: dict[int, dict[tuple[int, int], int]] = {k: {} for k in self.group}
        for i, j in sorted(zip(*np.nonzero(cand)), key=lambda e: (-meets[e], e)):
            i, j = int(i), int(j)
            if i in self.succ or j in self.pred or self._chain_head(j) == i:
                continue  # a thread is a path: one successor, one predecessor, no cycle
            self.succ[i], self.pred[j] = j, i
            self._try_fix(i, j, Relation.MEETS)  # a chain of meets is always consistent

    def identify_concurrency(self) -> None:
        best, best_share = self.best, self.best_share
        upper = np.triu(np.ones_like(best_share, dtype=bool), 1)
        cand = upper & (best_share > self.p.dominance) & ~self.removed
        self.discarded: list[tuple[str, Relation, str]] = []
        for group in CONCURRENCY_GROUPS:
            wanted = {r.index for r in group}
            pairs = [(int(i), int(j)) for i, j in zip(*np.nonzero(cand)) if best[i, j] in wanted and (i, j) not in self.fixed]
            for i, j in sorted(pairs, key=lambda e: (-best_share[e], e)):
                r = RELATIONS[best[i, j]]
                if not self._try_fix(i, j, r):
                    self.discarded.append((self.names[i], r, self.names[j]))

    def identify_subtasks(self) -> list[tuple[set[int], list[list[int]]]]:
        g = nx.Graph()
        g.add_nodes_from(range(len(self.names)))
        g.add_edges_from(self.fixed)
        result = []
        for comp in nx.connected_components(g):
            threads = self._threads(comp)
            result.extend(self._split(comp, threads))
        return result

    def subtask_order(self, members: list[set[int]]) -> np.ndarray:
        """(s, s) boolean: subtask a before subtask b (step 5), possibly with cycles from inconsistent data."""
        n, s = len(self.names), len(members)
        counts = Counter(i for m in members for i in m)
        own = np.zeros((s, n))
        for k, m in enumerate(members):
            own[k, [i for i in m if counts[i] == 1]] = 1.0
        before = ~self.removed & (self.prec_share > self.p.dominance) & (self.prec > self.prec.T)
        has_own = own.any(axis=1)
        bad = own @ (~before).astype(float) @ own.T
        order = has_own[:, None] & has_own[None, :] & (bad == 0)
        np.fill_diagonal(order, False)
        return order

    # ---------------------------------------------------------------------------------------- helpers

    def _chain_head(self, i: int) -> int:
        """The last action of the thread that continues from ``i`` (closing i -> j makes a cycle when it is i)."""
        while i in self.succ:
            i = self.succ[i]
        return i

    def _try_fix(self, i: int, j: int, r: Relation) -> bool:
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

    def _threads(self, comp: set[int]) -> list[list[int]]:
        heads = [i for i in comp if i not in self.pred]
        threads = []
        for h in sorted(heads):
            chain = [h]
            while chain[-1] in self.succ:
                chain.append(self.succ[chain[-1]])
            threads.append(chain)
        return threads

    def _split(self, comp: set[int], threads: list[list[int]]) -> list[tuple[set[int], list[list[int]]]]:
        """Split a component of more than two threads along its hub: the thread most others relate to."""
        if len(threads) <= 2:
            return [(comp, threads)]
        where = {i: t for t, thread in enumerate(threads) for i in thread}
        tg = nx.Graph()
        tg.add_nodes_from(range(len(threads)))
        for (i, j), r in self.fixed.items():
            if i in where and j in where and where[i] != where[j]:
                w = tg.get_edge_data(where[i], where[j], {"weight": 0})["weight"]
                tg.add_edge(where[i], where[j], weight=w + 1)
        hub = max(tg.nodes, key=lambda t: (tg.degree(t), tg.degree(t, weight="weight"), -t))
        rest = tg.subgraph(n for n in tg.nodes if n != hub)
        parts = list(nx.connected_components(rest))
        if len(parts) <= 1:
            return [(comp, threads)]  # no shared action to split along: a genuinely multimanual subtask
        out = []
        for part in sorted(parts, key=min):
            sub_threads = [threads[hub]] + [threads[t] for t in sorted(part)]
            sub = {i for t in sub_threads for i in t}
            out.extend(self._split(sub, sub_threads))
        return out

    # ---------------------------------------------------------------------------------------- result

    def run(self) -> TaskStructure:
        if not self.names:
            return TaskStructure(subtasks=(), left_out=self.left_out)
        self.remove_contradictions()
        self.identify_threads()
        self.identify_concurrency()
        groups = self.identify_subtasks()
        members = [m for m, _ in groups]
        strength = self._order_strength(members)
        order, closure = _acyclic(self.subtask_order(members), strength)
        sequence = self._demonstrated_order(members, order, strength)
        ids = {k: f"S{pos + 1}" for pos, k in enumerate(sequence)}
        names = _unique_names([self._name(members[k], members) for k in sequence])
        subtasks = tuple(self._subtask(ids[k], name, *groups[k]) for k, name in zip(sequence, names))
        reduced = order & ~((order.astype(int) @ closure.astype(int)) > 0)  # no edge implied by a longer path
        precedence = tuple(sorted((ids[a], ids[b]) for a, b in zip(*np.nonzero(reduced))))
        removed = tuple(
            (self.names[i], self.names[j]) for i, j in zip(*np.nonzero(np.triu(self.removed, 1)))
        )
        return TaskStructure(subtasks, precedence, self.left_out, removed)

    def explain(self, a: str, b: str, structure: TaskStructure) -> str:
        """The text of :func:`explain`, after :meth:`run`."""
        left_out = dict(structure.left_out)
        if a in left_out or b in left_out:
            return "\n".join(f"{x}: left out, {left_out[x]}" for x in (a, b) if x in left_out) + "\n"
        i, j = self.names.index(a), self.names.index(b)
        p, f, w = self.p, self.freq[i, j], self.together[i, j]
        lines = [f"{a} -> {b}: shown together in demonstrations of weight {w:g}"]
        seen = ", ".join(f"{RELATIONS[r].value} {f[r]:g}" for r in np.argsort(-f, kind="stable") if f[r] > 0)
        lines.append(f"  observed: {seen or 'never'}")
        both = self.prec[i, j] + self.prec[j, i]
        if both:
            counts = f"before/meets {self.prec[i, j]:g} vs after/met_by {self.prec[j, i]:g}"
            if self.mostly[i, j]:
                minority = min(self.prec[i, j], self.prec[j, i]) / both
                verdict = "removed as contradictory" if self.removed[i, j] else "kept"
                lines.append(f"  step 1: {counts}; minority {minority:.0%} (threshold {p.contradiction:.0%}): {verdict}")
            else:
                lines.append(f"  step 1: {counts}; not mostly precedence (or predominantly concurrent): no contradiction")
        fixed = self.fixed.get((min(i, j), max(i, j)))
        if fixed is not None:
            r = fixed if i < j else fixed.inverse
            step = 2 if r is Relation.MEETS else 3
            lines.append(f"  step {step}: fixed {a} {r.value} {b}")
        else:
            share, best = self.best_share[i, j], RELATIONS[self.best[i, j]]
            concurrent = f"{best.value} in {share:.0%}" if share > 0 else "no concurrent relation"
            lines.append(f"  steps 2-3: meets in {self.share[i, j, M]:.0%}, {concurrent} of the demonstrations showing "
                         f"both (fixed above {p.dominance:.0%}): nothing fixed")
            rejected = [r for x, r, y in self.discarded if (x, y) == (a, b)] + [r.inverse for x, r, y in self.discarded if (x, y) == (b, a)]
            if rejected:
                lines.append(f"  step 3: {a} {rejected[0].value} {b} was predominant but contradicted relations fixed before")
        sa, sb = structure.subtask_of(a), structure.subtask_of(b)
        where = lambda ss: "/".join(f"{t.id} {t.name}" for t in ss)  # noqa: E731
        common = [t for t in sa if t in sb]
        if common:
            lines.append(f"  step 4: both in subtask {where(common)}")
        else:
            closure = structure.precedence_graph(closure=True)
            order = [(x.id, y.id) for x in sa for y in sb if closure.has_edge(x.id, y.id)]
            order += [(y.id, x.id) for x in sa for y in sb if closure.has_edge(y.id, x.id)]
            relation = " and ".join(f"{x} before {y}" for x, y in order) or "no order between them"
            lines.append(f"  step 5: subtasks {where(sa)} and {where(sb)}: {relation}")
        return "\n".join(lines) + "\n"

    def _subtask(self, sid: str, name: str, members: set[int], threads: list[list[int]]) -> Subtask:
        rels = sorted(
            (FixedRelation(self.names[i], r, self.names[j]).basic()
             for (i, j), r in self.fixed.items() if i in members and j in members),
            key=lambda f: (f.source, f.target),
        )
        named = [tuple(self.names[i] for i in t) for t in threads]
        named.sort(key=lambda t: (-len(t), t))
        kind = subtask_kind(len(named))
        return Subtask(sid, name, tuple(sorted(self.names[i] for i in members)), tuple(named), kind, tuple(rels))

    def _name(self, m: set[int], members: list[set[int]]) -> str:
        shared = {i for other in members if other is not m for i in other}
        own = [i for i in m if i not in shared] or list(m)
        objects = Counter(self.objects[i] for i in own if self.objects[i])
        if objects:
            return min(objects, key=lambda o: (-objects[o], o))
        return min(split_action(self.names[i])[0] for i in own)

    def _order_strength(self, members: list[set[int]]) -> np.ndarray:
        """How often (unweighted count of demonstrations) subtask a came first, relative to b."""
        own = np.zeros((len(members), len(self.names)))
        for k, m in enumerate(members):
            own[k, list(m)] = 1.0 / len(m)
        return own @ self.first @ own.T

    def _demonstrated_order(self, members: list[set[int]], order: np.ndarray, strength: np.ndarray) -> list[int]:
        """A topological order of the precedence, preferring the order most often demonstrated."""
        score = (strength - strength.T).sum(axis=1)
        g = nx.DiGraph()
        g.add_nodes_from(range(len(members)))
        g.add_edges_from(zip(*np.nonzero(order)))
        key = {k: (-score[k], min(self.names[i] for i in members[k])) for k in g.nodes}
        return list(nx.lexicographical_topological_sort(g, key=lambda k: key[k]))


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


def _unique_names(names: list[str]) -> list[str]:
    seen: Counter[str] = Counter()
    out = []
    for n in names:
        seen[n] += 1
        out.append(n if seen[n] == 1 else f"{n}_{seen[n]}")
    return out

