"""The temporal task model: per ordered action pair, the weighted frequencies of the 13 relations.

Paper, Section IV-C. The graph is fully connected over the actions; edge (a, b) holds how often (weighted)
each relation was observed between a segment of a and a segment of b, and the contrary edge (b, a) holds
the inverses. Hands are abstracted away.

Frequencies are accumulated in fixed point (:data:`WEIGHT_QUANTUM` per unit) so that adding the same
demonstrations in any order gives exactly the same model, whatever the weights.
"""

from __future__ import annotations

import operator
import pathlib
from dataclasses import dataclass
from typing import Any, Iterable, Iterator

import numpy as np

from ttm.allen import DEFAULT_MARGIN, INVERSE_INDEX, MAX_MARGIN, RELATIONS, Relation, parse_relation
from ttm.counts import MAX_FREQUENCY, MAX_TOTAL_WEIGHT, WEIGHT_QUANTUM, SparseCounts, units
from ttm.demonstration import MAX_WEIGHT, Demonstration
from ttm.errors import ModelError
from ttm.files import MAX_BYTES, Invalid, decode, number, parse_json, read_bytes, shown, too_big, write_atomic
from ttm.model_file import MAX_MODEL_BYTES, MODEL_FORMAT, Edges, ModelDocument, document_text, read_edges
from ttm.pairs import MAX_ACTIONS, component_labels, local_pairs, pair_key
from ttm.tally import Shown, count_relations, count_shown

__all__ = [
    "MAX_ACTIONS", "MAX_FREQUENCY", "MAX_TOTAL_WEIGHT", "MODEL_FORMAT", "WEIGHT_QUANTUM", "ModelArrays", "ModelError",
    "TemporalTaskModel",
]

_N = len(RELATIONS)
_ACTION, _START, _END = (operator.attrgetter(a) for a in ("action", "start", "end"))


@dataclass(frozen=True)
class ModelArrays:
    """A read-only snapshot of a model for inference, indexed like ``actions``.

    Attributes:
        actions: action names.
        frequencies: (n, n, 13) weighted relation frequencies, ``[a, b, r]`` = how often a r b (a model's
            snapshot stores them relation-major: ``frequencies[:, :, r]`` is contiguous).
        together: (n, n) weight of the demonstrations showing both actions; the diagonal is the
            support of each action.
        first_before: (n, n) number of demonstrations (unweighted) in which a first starts strictly before b.
        total_weight: the summed weight of all demonstrations.
        forbidden: the model's :meth:`TemporalTaskModel.forbid` rules, ``(a, relation, b)``.
    """

    actions: tuple[str, ...]
    frequencies: np.ndarray
    together: np.ndarray
    first_before: np.ndarray
    total_weight: float
    forbidden: frozenset[tuple[str, Relation, str]] = frozenset()


class TemporalTaskModel:
    """An incrementally learned, weighted temporal task model.

    Storage is sparse (:class:`~ttm.counts.SparseCounts`): one entry per action pair observed together
    and per relation observed between them, so memory and file size follow what the demonstrations show,
    not the square of the vocabulary. Inference runs per group of actions that were ever shown together
    (:meth:`components`).

    Args:
        margin: the soft Allen margin in seconds used to relate segments (default 0.33 s).

    Example:
        >>> model = TemporalTaskModel()
        >>> for demo in load_demonstrations("tasks/cleanup/demonstrations"):   # doctest: +SKIP
        ...     model.add(demo)
        >>> model.forbid("pour milk", Relation.BEFORE, "pour cereals")         # doctest: +SKIP
    """

    def __init__(self, margin: float = DEFAULT_MARGIN):
        try:
            self.margin = float(number(margin, "the margin (s)", 0, MAX_MARGIN))
        except Invalid as e:
            raise ModelError(str(e)) from None
        self._names: list[str] = []
        self._index: dict[str, int] = {}
        # Keys: an action id; a pair (lo, hi) of ids as lo * MAX_ACTIONS + hi; a pair's relation of lo to
        # hi as pair * 13 + relation; which of a pair came first as pair * 2 + (0: lo, 1: hi).
        self._support = SparseCounts()
        self._together = SparseCounts()
        self._freq = SparseCounts()
        self._first = SparseCounts()
        self._total = 0
        self._count = 0
        self._peak = 0  # an upper bound of every frequency (units), kept below 2**62
        self._forbidden: set[tuple[str, int, str]] = set()
        self._snapshot: tuple[ModelArrays, ...] | None = None

    # ---------------------------------------------------------------------------------------- reading

    @property
    def actions(self) -> tuple[str, ...]:
        """The actions seen so far, in order of first appearance."""
        return tuple(self._names)

    @property
    def n_demonstrations(self) -> int:
        return self._count

    @property
    def total_weight(self) -> float:
        return self._total * WEIGHT_QUANTUM

    @property
    def forbidden(self) -> frozenset[tuple[str, Relation, str]]:
        """The ``(a, relation, b)`` frequencies frozen at zero by :meth:`forbid` (one per pair, as given)."""
        return frozenset((a, RELATIONS[r], b) for a, r, b in self._forbidden)

    @property
    def nbytes(self) -> int:
        """The memory the counts hold (it grows with the pairs and relations observed)."""
        return sum(c.nbytes for c in (self._support, self._together, self._freq, self._first))

    def _id(self, action: str) -> int:
        try:
            return self._index[action]
        except KeyError:
            raise ModelError(f"unknown action {action!r} (the model has {len(self._names)} actions)") from None

    def frequencies(self, a: str, b: str) -> dict[Relation, float]:
        """The weighted frequency of every relation observed from action ``a`` to action ``b``."""
        ia, ib = self._id(a), self._id(b)
        if ia == ib:
            return {r: 0.0 for r in RELATIONS}
        row = self._freq.get(pair_key(min(ia, ib), max(ia, ib)) * _N + np.arange(_N))
        if ia > ib:
            row = row[INVERSE_INDEX]
        return {r: float(row[i]) * WEIGHT_QUANTUM for i, r in enumerate(RELATIONS)}

    def support(self, action: str) -> float:
        """The summed weight of the demonstrations that show ``action``."""
        return float(self._support.get([self._id(action)])[0]) * WEIGHT_QUANTUM

    def arrays(self) -> ModelArrays:
        """A dense snapshot over all actions, in order of first appearance (read-only; later updates do
        not change it). It takes (actions², 13) floats: for a large vocabulary use :meth:`components`."""
        ids = np.arange(len(self._names))
        return self._dense(ids, [c.items() for c in (self._together, self._freq, self._first)])

    def components(self) -> tuple[ModelArrays, ...]:
        """One dense snapshot per group of actions linked by being shown together (read-only; cached
        until the model changes); no relation, order or subtask of inference crosses two of them.

        Components come in the order of their first action by name, and hold their actions sorted.
        """
        if self._snapshot is None:
            n = len(self._names)
            pairs, weight = self._together.items()
            pairs = pairs[weight != 0]  # a pair shown only at weight 0 is not in the file either
            label = component_labels(n, pairs // MAX_ACTIONS, pairs % MAX_ACTIONS)
            by_name = np.array(sorted(range(n), key=self._names.__getitem__), dtype=np.int64)
            _, first, inverse = np.unique(label[by_name], return_index=True, return_inverse=True)
            comp = np.empty(n, dtype=np.int64)  # components numbered in the order of their first name
            comp[by_name] = np.argsort(np.argsort(first))[inverse]
            members = by_name[np.argsort(comp[by_name], kind="stable")]
            ids = np.split(members, np.cumsum(np.bincount(comp, minlength=len(first)))[:-1]) if n else []
            # Each counter's entries, grouped by the component of their pair (one pass, not one per component).
            grouped = []
            for counts, per in ((self._together, 1), (self._freq, _N), (self._first, 2)):
                keys, values = counts.items()
                at = comp[keys // per // MAX_ACTIONS] if len(keys) else np.zeros(0, np.int64)
                order = np.argsort(at, kind="stable")
                bounds = np.searchsorted(at[order], np.arange(len(ids) + 1))
                grouped.append([(keys[order[a:b]], values[order[a:b]]) for a, b in zip(bounds[:-1], bounds[1:])])
            self._snapshot = tuple(self._dense(g, [grouped[0][k], grouped[1][k], grouped[2][k]]) for k, g in enumerate(ids))
        return self._snapshot

    def _dense(self, ids: np.ndarray, entries: list[tuple[np.ndarray, np.ndarray]]) -> ModelArrays:
        """The snapshot over actions ``ids`` from the (keys, totals) of together, frequencies and first
        (entries of other actions are ignored)."""
        n = len(ids)
        local = np.full(len(self._names), -1, dtype=np.int64)
        local[ids] = np.arange(n)
        # Relation-major storage, (13, n, n): inference reads one relation of every pair at a time.
        per_relation, together, first = np.zeros((_N, n, n)), np.zeros((n, n)), np.zeros((n, n), dtype=np.int64)
        together[np.arange(n), np.arange(n)] = self._support.get(ids).astype(float) * WEIGHT_QUANTUM
        (tk, tv), (fk, fv), (ok_, ov) = entries
        lo, hi, ok = local_pairs(tk, local)
        together[lo, hi] = together[hi, lo] = tv[ok].astype(float) * WEIGHT_QUANTUM
        lo, hi, ok = local_pairs(fk // _N, local)
        r = fk[ok] % _N
        per_relation[r, lo, hi] = per_relation[INVERSE_INDEX[r], hi, lo] = fv[ok].astype(float) * WEIGHT_QUANTUM
        lo, hi, ok = local_pairs(ok_ // 2, local)
        hi_first = (ok_[ok] % 2).astype(bool)
        first[np.where(hi_first, hi, lo), np.where(hi_first, lo, hi)] = ov[ok]
        for a in (per_relation, together, first):
            a.flags.writeable = False
        freq = np.moveaxis(per_relation, 0, 2)  # indexed [a, b, r], as documented
        names = tuple(self._names[i] for i in ids)
        return ModelArrays(names, freq, together, first, self.total_weight, self.forbidden)

    # ---------------------------------------------------------------------------------------- updating

    def _ids(self, actions: list[str]) -> np.ndarray:
        """The ids of ``actions``; a new action gets the next id."""
        for a in dict.fromkeys(a for a in actions if a not in self._index):  # new ones, in order
            if len(self._names) >= MAX_ACTIONS:
                raise ModelError(f"a model holds at most {MAX_ACTIONS} actions; {a!r} is one more")
            self._index[a] = len(self._names)
            self._names.append(a)
        return np.fromiter(map(self._index.__getitem__, actions), np.int64, len(actions))

    def add(self, demo: Demonstration, weight: float | None = None) -> None:
        """Add one demonstration: every pair of segments of different actions counts its relation.

        Args:
            demo: the demonstration; all its tracks count alike (hands are abstracted away).
            weight: overrides ``demo.weight``.

        Raises:
            ModelError: for a negative or non-finite weight.
        """
        self.update([demo], weight)

    def update(self, demos: Iterable[Demonstration], weight: float | None = None) -> None:
        """Add many demonstrations at once; the same model as :meth:`add` one by one, much faster.

        Repeated occurrences of an action count every pair of occurrences; pairs of occurrences of the
        same action are not counted (the model has no self-edges). All weights are checked before the
        model changes.
        """
        demos = list(demos)
        units = np.array([self._weight_units(d, weight) for d in demos], dtype=np.int64)
        sizes = np.array([sum(len(t) for t in d.tracks.values()) for d in demos], dtype=np.int64)
        segments = [s for d in demos for t in d.tracks.values() for s in t]
        known = len(self._names)
        try:
            ids = self._ids(list(map(_ACTION, segments)))
            starts = np.fromiter(map(_START, segments), float, len(segments))
            shown = Shown.of(np.repeat(np.arange(len(demos)), sizes), ids, starts)
            peak = self._check_range(shown, units)
        except ModelError:
            for name in self._names[known:]:  # the model stays as it was
                del self._index[name]
            del self._names[known:]
            raise
        ends = np.fromiter(map(_END, segments), float, len(segments))
        count_relations(self._freq, ids, starts, ends, units, sizes, self.margin)
        self._support.add(shown.action, units[shown.demo])
        count_shown(self._together, self._first, shown, units)
        self._total += int(units.sum())
        self._count += len(demos)
        self._peak = peak
        self._apply_forbidden()

    @staticmethod
    def _weight_units(demo: Demonstration, weight: float | None) -> int:
        w = demo.weight if weight is None else weight
        try:
            return units(number(w, "weight", 0, MAX_WEIGHT))
        except Invalid as e:
            raise ModelError(f"demonstration {demo.name!r}: {e}") from None

    def _check_range(self, shown: Shown, units: np.ndarray) -> int:
        """The new bound of every frequency, after checking that the total and the frequencies stay exact.

        Raises:
            ModelError: when the model would leave the range it holds exactly.
        """
        total = self._total + int(units.sum())
        if total > 2**53:
            raise ModelError(f"the summed weight would reach {total * WEIGHT_QUANTUM:.6g}, above the model's exact "
                             f"limit {MAX_TOTAL_WEIGHT:.6g}")
        peak = self._peak + shown.peak_growth(units)
        if peak > 2**62:
            raise ModelError(f"relation frequencies could reach {peak * WEIGHT_QUANTUM:.6g}, above the model's exact "
                             f"limit {MAX_FREQUENCY:.6g} (lower the weights)")
        return peak

    def forbid(self, a: str, relation: Relation | str, b: str) -> None:
        """Freeze the frequency of ``a relation b`` at zero for good, and the contrary edge's inverse.

        The paper's "never pour the milk before the cereals": ``forbid("pour milk", "before",
        "pour cereals")``. Actions not seen yet are accepted: the rule applies once they appear.

        Raises:
            ModelError: for an unknown relation or ``a == b``.
        """
        try:
            r = parse_relation(relation) if isinstance(relation, str) else relation
        except ValueError as e:
            raise ModelError(str(e)) from None
        if a == b:
            raise ModelError(f"forbid needs two different actions, got {a!r} twice")
        self._forbidden.add((a, r.index, b))
        self._apply_forbidden()

    def _apply_forbidden(self) -> None:
        self._snapshot = None
        keys = [
            pair_key(min(ia, ib), max(ia, ib)) * _N + (r if ia < ib else int(INVERSE_INDEX[r]))
            for a, r, b in self._forbidden if a in self._index and b in self._index
            for ia, ib in [(self._index[a], self._index[b])]
        ]
        if keys:
            keys = np.unique(np.array(keys, dtype=np.int64))
            self._freq.set(keys, np.zeros(len(keys), dtype=np.int64))

    def copy(self) -> "TemporalTaskModel":
        """An independent copy."""
        other = TemporalTaskModel(self.margin)
        other._names, other._index = list(self._names), dict(self._index)
        for name in ("_support", "_together", "_freq", "_first"):
            setattr(other, name, getattr(self, name).copy())
        other._total, other._count, other._forbidden = self._total, self._count, set(self._forbidden)
        other._peak = self._peak
        return other

    # ---------------------------------------------------------------------------------------- comparing

    def _canonical(self) -> tuple:
        rank = np.argsort(np.argsort(np.array(self._names, dtype=object))) if self._names else np.zeros(0, np.int64)

        def named(counts: SparseCounts, per_pair: int, flip) -> tuple:
            keys, values = counts.items()
            nz = values != 0
            keys, values = keys[nz], values[nz]
            pair, sub = keys // per_pair, keys % per_pair
            lo, hi = rank[pair // MAX_ACTIONS], rank[pair % MAX_ACTIONS]
            swap = lo > hi
            sub = np.where(swap, flip[sub], sub)
            key = (np.minimum(lo, hi) * MAX_ACTIONS + np.maximum(lo, hi)) * per_pair + sub
            order = np.argsort(key)
            return key[order].tobytes(), values[order].tobytes()

        ids, support = self._support.items()
        return (
            self.margin, self._total, self._count, frozenset(self._forbidden), tuple(sorted(self._names)),
            tuple(sorted((self._names[i], int(v)) for i, v in zip(ids, support) if v)),
            named(self._together, 1, np.zeros(1, np.int64)), named(self._freq, _N, INVERSE_INDEX),
            named(self._first, 2, np.array([1, 0])),
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, TemporalTaskModel) and self._canonical() == other._canonical()

    def __repr__(self) -> str:
        return (
            f"TemporalTaskModel({len(self._names)} actions, {self._count} demonstrations, "
            f"weight {self.total_weight:g}, margin {self.margin:g} s)"
        )

    # ---------------------------------------------------------------------------------------- files

    def _file(self) -> tuple[list[tuple[str, int]], Edges]:
        """The document's actions (sorted by name, with their support) and its edges as columns: one per
        pair shown together, ``from`` < ``to`` by name, sorted by (``from``, ``to``); the contrary edge
        holds the inverses and is not written."""
        n = len(self._names)
        by_name = np.array(sorted(range(n), key=self._names.__getitem__), dtype=np.int64)
        rank = np.empty(n, dtype=np.int64)
        rank[by_name] = np.arange(n)
        actions = list(zip((self._names[i] for i in by_name.tolist()), self._support.get(by_name).tolist()))
        keys, together = self._together.items()
        shown = together != 0
        keys, together = keys[shown], together[shown]
        lo, hi = rank[keys // MAX_ACTIONS], rank[keys % MAX_ACTIONS]
        flip = lo > hi
        source, target = np.where(flip, hi, lo), np.where(flip, lo, hi)
        first = np.stack([self._first.get(keys * 2), self._first.get(keys * 2 + 1)], axis=1)
        first[flip] = first[flip, ::-1]
        order = np.argsort(source * max(n, 1) + target)
        place = np.empty(len(keys), dtype=np.int64)
        place[order] = np.arange(len(keys))
        fk, fv = self._freq.items()
        fk, fv = fk[fv != 0], fv[fv != 0]
        pair, relation = fk // _N, fk % _N
        at = np.minimum(np.searchsorted(keys, pair), max(len(keys) - 1, 0))
        ok = keys[at] == pair if len(keys) else np.zeros(len(pair), bool)  # a pair not shown is not written
        edge, relation, fv = at[ok], relation[ok], fv[ok]
        relation = np.where(flip[edge], INVERSE_INDEX[relation], relation)
        edge = place[edge]
        by_edge = np.lexsort((relation, edge))
        return actions, Edges(source[order], target[order], together[order], first[order], edge[by_edge],
                              relation[by_edge], fv[by_edge])

    def to_dict(self) -> dict[str, Any]:
        """The ``ttm-model/1`` document (see :meth:`_file`); :meth:`dumps` writes the same without building it."""
        actions, e = self._file()
        names = [a for a, _ in actions]
        bounds = np.searchsorted(e.freq_edge, np.arange(len(e.source) + 1)).tolist()
        relation, value = e.freq_relation.tolist(), e.freq_value.tolist()
        edges = [
            {"from": names[a], "to": names[b], "together": t * WEIGHT_QUANTUM, "first_before": first,
             "frequencies": {RELATIONS[relation[k]].value: value[k] * WEIGHT_QUANTUM for k in range(bounds[i], bounds[i + 1])}}
            for i, (a, b, t, first) in enumerate(zip(e.source.tolist(), e.target.tolist(), e.together.tolist(), e.first.tolist()))
        ]
        return {
            "format": MODEL_FORMAT,
            "margin": self.margin,
            "demonstrations": self._count,
            "total_weight": self.total_weight,
            "actions": [{"name": a, "support": support * WEIGHT_QUANTUM} for a, support in actions],
            "edges": edges,
            "forbidden": [
                {"from": a, "relation": RELATIONS[r].value, "to": b} for a, r, b in sorted(self._forbidden)
            ],
        }

    def chunks(self) -> Iterator[str]:
        """The model file's text in chunks (what :meth:`save` writes; memory bounded by a chunk of edges)."""
        actions, edges = self._file()
        return document_text(self.margin, self._count, self._total, actions, edges, sorted(self._forbidden))

    def dumps(self) -> str:
        """The model file's text (what :meth:`save` writes): ``json.dumps(self.to_dict(), indent=1) + "\\n"``."""
        return "".join(self.chunks())

    def save(self, path: str | pathlib.Path) -> None:
        """Write the model as JSON, atomically: a crash mid-save leaves the old file whole."""
        write_atomic(path, self.chunks())

    @classmethod
    def from_dict(cls, d: Any, file: str | None = None) -> "TemporalTaskModel":
        """Read a ``ttm-model/1`` document.

        Raises:
            ModelError: naming the file and the item at fault.
        """
        where = f"{file}: " if file else ""
        if not isinstance(d, dict) or d.get("format") != MODEL_FORMAT:
            got = d.get("format") if isinstance(d, dict) else type(d).__name__
            raise ModelError(f"{where}not a {MODEL_FORMAT} document (format: {shown(got)})")
        doc = ModelDocument(d, where)
        model = cls(doc.margin)
        ids = model._ids([name for name, _ in doc.actions])
        model._support.add(ids, np.array([support for _, support in doc.actions], dtype=np.int64))
        together, first, freq = [], [], []
        for a, b, shown_together, (a_first, b_first), relations in doc.edges:
            ia, ib = model._index[a], model._index[b]
            pair, up = int(pair_key(min(ia, ib), max(ia, ib))), ia < ib
            together.append((pair, shown_together))
            first += [(pair * 2, a_first if up else b_first), (pair * 2 + 1, b_first if up else a_first)]
            freq += [(pair * _N + (r if up else int(INVERSE_INDEX[r])), value) for r, value in relations.items()]
        for counts, entries in ((model._together, together), (model._first, first), (model._freq, freq)):
            keys, values = np.array(entries, dtype=np.int64).reshape(-1, 2).T
            counts.add(keys, values)
        model._forbidden = set(doc.forbidden)
        model._count, model._total, model._peak = doc.count, doc.total, doc.peak
        model._apply_forbidden()
        return model

    @classmethod
    def load(cls, path: str | pathlib.Path) -> "TemporalTaskModel":
        """Read a model file written by :meth:`save`.

        Raises:
            ModelError: for a missing, empty or malformed file, naming it.
        """
        data = read_bytes(path, "model", ModelError, MAX_MODEL_BYTES)
        columns = read_edges(data, f"{path}: ")
        if columns is not None:
            return cls._from_columns(*columns)
        if len(data) > MAX_BYTES:
            raise too_big(path, "model", ModelError, MAX_BYTES)
        return cls.from_dict(parse_json(decode(data, path, "model", ModelError), str(path), ModelError), str(path))

    @classmethod
    def _from_columns(cls, doc: ModelDocument, edges: Edges) -> "TemporalTaskModel":
        """The model of a checked document whose edges come as columns (the same model as :meth:`from_dict`)."""
        model = cls(doc.margin)
        ids = model._ids([name for name, _ in doc.actions])
        model._support.add(ids, np.array([support for _, support in doc.actions], dtype=np.int64))
        a, b = ids[edges.source], ids[edges.target]
        pair, up = pair_key(np.minimum(a, b), np.maximum(a, b)), a < b
        model._together.add(pair, edges.together)
        model._first.add(np.stack([pair * 2, pair * 2 + 1], axis=1).ravel(),
                         np.where(up[:, None], edges.first, edges.first[:, ::-1]).ravel())
        r = edges.freq_relation
        model._freq.add(pair[edges.freq_edge] * _N + np.where(up[edges.freq_edge], r, INVERSE_INDEX[r]), edges.freq_value)
        model._forbidden = set(doc.forbidden)
        model._count, model._total, model._peak = doc.count, doc.total, doc.peak
        model._apply_forbidden()
        return model
