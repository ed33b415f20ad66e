"""The temporal task model: per ordered action pair, the weighted frequencies of the 13 relations.

Paper, Section IV-C. The graph is fully connected over the actions; edge (a, b) holds how often (weighted)
each relation was observed between a segment of a and a segment of b, and the contrary edge (b, a) holds
the inverses. Hands are abstracted away.

Frequencies are accumulated in fixed point (:data:`WEIGHT_QUANTUM` per unit) so that adding the same
demonstrations in any order gives exactly the same model, whatever the weights.
"""

from __future__ import annotations

import functools
import json
import pathlib
from collections import Counter
from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np

from ttm.allen import DEFAULT_MARGIN, INVERSE_INDEX, MAX_MARGIN, RELATIONS, Relation, parse_relation, relate_arrays
from ttm.demonstration import MAX_WEIGHT, Demonstration
from ttm.errors import InputError
from ttm.files import Invalid, array, fields, name as checked_name, number, read_json, shown, write_atomic

MODEL_FORMAT = "ttm-model/1"
WEIGHT_QUANTUM = 1e-6
"""Frequencies are integers in units of this weight; a demonstration's weight is rounded to it."""
MAX_TOTAL_WEIGHT = 2**53 * WEIGHT_QUANTUM
"""The largest summed weight of a model (about 9.007e9): supports and ``together`` are summed exactly, in
any order, up to 2**53 units. One demonstration weighs at most :data:`ttm.demonstration.MAX_WEIGHT`."""
MAX_FREQUENCY = 2**62 * WEIGHT_QUANTUM
"""The largest relation frequency (about 4.6e12): a frequency counts every pair of occurrences, so actions
that recur in heavy demonstrations reach it first; int64 holds it exactly."""

_N = len(RELATIONS)


class ModelError(InputError):
    """An invalid model file or model operation; the message names the file and the item."""


@dataclass(frozen=True)
class ModelArrays:
    """A read-only snapshot of a model for inference, indexed like ``actions``.

    Attributes:
        actions: action names.
        frequencies: (n, n, 13) weighted relation frequencies, ``[a, b, r]`` = how often a r b.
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
        self._freq = np.zeros((0, 0, _N), dtype=np.int64)
        self._together = np.zeros((0, 0), dtype=np.int64)
        self._first = np.zeros((0, 0), dtype=np.int64)
        self._total = 0
        self._count = 0
        self._peak = 0  # an upper bound of every frequency (units), kept below 2**62
        self._forbidden: set[tuple[str, int, str]] = set()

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

    def _id(self, action: str) -> int:
        try:
            return self._index[action]
        except KeyError:
            raise ModelError(f"unknown action {action!r} (the model has {len(self._names)} actions)") from None

    def frequencies(self, a: str, b: str) -> dict[Relation, float]:
        """The weighted frequency of every relation observed from action ``a`` to action ``b``."""
        row = self._freq[self._id(a), self._id(b)]
        return {r: float(row[i]) * WEIGHT_QUANTUM for i, r in enumerate(RELATIONS)}

    def support(self, action: str) -> float:
        """The summed weight of the demonstrations that show ``action``."""
        i = self._id(action)
        return float(self._together[i, i]) * WEIGHT_QUANTUM

    def arrays(self) -> ModelArrays:
        """A snapshot for inference (copies: later updates do not change it)."""
        n = len(self._names)
        return ModelArrays(
            actions=tuple(self._names),
            frequencies=self._freq[:n, :n].astype(float) * WEIGHT_QUANTUM,
            together=self._together[:n, :n].astype(float) * WEIGHT_QUANTUM,
            first_before=self._first[:n, :n].copy(),
            total_weight=self.total_weight,
            forbidden=self.forbidden,
        )

    # ---------------------------------------------------------------------------------------- updating

    def _ids(self, actions: Iterable[str]) -> np.ndarray:
        ids = []
        for a in actions:
            i = self._index.get(a)
            if i is None:
                i = self._index[a] = len(self._names)
                self._names.append(a)
            ids.append(i)
        n = len(self._names)
        if n > self._freq.shape[0]:  # grow by doubling: amortised O(1) per new action
            cap = max(8, 2 * self._freq.shape[0], n)
            old = self._freq.shape[0]
            for name in ("_freq", "_together", "_first"):
                grown = np.zeros((cap, cap) + getattr(self, name).shape[2:], dtype=np.int64)
                grown[:old, :old] = getattr(self, name)
                setattr(self, name, grown)
        return np.asarray(ids, dtype=np.int64)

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
        peak = self._check_range(demos, units)
        sizes = np.array([sum(len(t) for t in d.tracks.values()) for d in demos], dtype=np.int64)
        segments = [s for d in demos for t in d.tracks.values() for s in t]
        ids = self._ids(s.action for s in segments)
        starts = np.fromiter((s.start for s in segments), float, len(segments))
        ends = np.fromiter((s.end for s in segments), float, len(segments))
        n = len(self._names)
        offsets = np.concatenate([[0], np.cumsum(sizes)])
        # Chunks bound the memory of the pairwise arrays (about 2 million pairs at a time).
        pairs_so_far = np.cumsum(sizes * (sizes - 1) // 2)
        chunk_start = 0
        while chunk_start < len(demos):
            done = pairs_so_far[chunk_start - 1] if chunk_start else 0
            stop = max(chunk_start + 1, int(np.searchsorted(pairs_so_far, done + 2_000_000)))
            self._count_pairs(ids, starts, ends, units, offsets, sizes, range(chunk_start, min(stop, len(demos))))
            chunk_start = stop
        demo_of = np.repeat(np.arange(len(demos)), sizes)
        presence = np.zeros((len(demos), n))
        presence[demo_of, ids] = 1.0
        # Float sums of integers below 2**53 are exact, so the result does not depend on the order.
        self._together[:n, :n] += np.rint((presence * units[:, None]).T @ presence).astype(np.int64)
        first = np.full((len(demos), n), np.inf)
        np.minimum.at(first, (demo_of, ids), starts)
        step = max(1, 4_000_000 // max(1, n * n))
        for k in range(0, len(demos), step):
            f = first[k:k + step]
            self._first[:n, :n] += ((f[:, :, None] < f[:, None, :]) & np.isfinite(f)[:, None, :]).sum(axis=0)
        self._total += int(units.sum())
        self._count += len(demos)
        self._peak = peak
        self._apply_forbidden()

    @staticmethod
    def _weight_units(demo: Demonstration, weight: float | None) -> int:
        w = demo.weight if weight is None else weight
        try:
            return _units(number(w, "weight", 0, MAX_WEIGHT))
        except Invalid as e:
            raise ModelError(f"demonstration {demo.name!r}: {e}") from None

    def _check_range(self, demos: list[Demonstration], units: np.ndarray) -> int:
        """The new bound of every frequency, after checking that the total and the frequencies stay exact.

        A frequency grows per demonstration by at most its weight times the product of the two largest
        occurrence counts of different actions.

        Raises:
            ModelError: when the model would leave the range it holds exactly.
        """
        total = self._total + int(units.sum())
        if total > 2**53:
            raise ModelError(f"the summed weight would reach {total * WEIGHT_QUANTUM:.6g}, above the model's exact "
                             f"limit {MAX_TOTAL_WEIGHT:.6g}")
        peak = self._peak
        for d, u in zip(demos, units.tolist()):
            top = sorted(Counter(s.action for t in d.tracks.values() for s in t).values())[-2:]
            peak += top[0] * top[1] * u if len(top) == 2 else 0
        if peak > 2**62:
            raise ModelError(f"relation frequencies could reach {peak * WEIGHT_QUANTUM:.6g}, above the model's exact "
                             f"limit {MAX_FREQUENCY:.6g} (lower the weights)")
        return peak

    def _count_pairs(self, ids, starts, ends, units, offsets, sizes, demos: range) -> None:
        pairs = [_upper_pairs(int(sizes[k])) for k in demos]
        i = np.concatenate([p[0] + offsets[k] for p, k in zip(pairs, demos)])
        j = np.concatenate([p[1] + offsets[k] for p, k in zip(pairs, demos)])
        w = np.repeat(units[demos.start:demos.stop], [p[0].size for p in pairs])
        keep = ids[i] != ids[j]
        i, j, w = i[keep], j[keep], w[keep]
        rel = relate_arrays(starts[i], ends[i], starts[j], ends[j], self.margin)
        cap = self._freq.shape[0]
        flat = np.concatenate([(ids[i] * cap + ids[j]) * _N + rel, (ids[j] * cap + ids[i]) * _N + INVERSE_INDEX[rel]])
        np.add.at(self._freq.reshape(-1), flat, np.concatenate([w, w]))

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
        for a, r, b in self._forbidden:
            if a in self._index and b in self._index:
                ia, ib = self._index[a], self._index[b]
                self._freq[ia, ib, r] = 0
                self._freq[ib, ia, INVERSE_INDEX[r]] = 0

    def copy(self) -> "TemporalTaskModel":
        """An independent copy."""
        other = TemporalTaskModel(self.margin)
        other._names, other._index = list(self._names), dict(self._index)
        other._freq, other._together, other._first = self._freq.copy(), self._together.copy(), self._first.copy()
        other._total, other._count, other._forbidden = self._total, self._count, set(self._forbidden)
        other._peak = self._peak
        return other

    # ---------------------------------------------------------------------------------------- comparing

    def _canonical(self) -> tuple:
        n = len(self._names)
        order = np.argsort(np.array(self._names, dtype=object)) if n else np.zeros(0, dtype=np.int64)
        ix = np.ix_(order, order)
        return (
            self.margin, self._total, self._count, frozenset(self._forbidden), tuple(sorted(self._names)),
            self._freq[:n, :n][ix].tobytes(), self._together[:n, :n][ix].tobytes(), self._first[:n, :n][ix].tobytes(),
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, TemporalTaskModel) and self._canonical() == other._canonical()

    def __repr__(self) -> str:
        return (
            f"TemporalTaskModel({len(self._names)} actions, {self._count} demonstrations, "
            f"weight {self.total_weight:g}, margin {self.margin:g} s)"
        )

    # ---------------------------------------------------------------------------------------- files

    def to_dict(self) -> dict[str, Any]:
        """The ``ttm-model/1`` document: one edge per unordered pair (``from`` < ``to``); the contrary edge
        holds the inverses and is not written."""
        names = sorted(self._names)
        edges = []
        for x, a in enumerate(names):
            ia = self._index[a]
            for b in names[x + 1:]:
                ib = self._index[b]
                if self._together[ia, ib] == 0:
                    continue
                row = self._freq[ia, ib]
                edges.append({
                    "from": a, "to": b,
                    "together": float(self._together[ia, ib]) * WEIGHT_QUANTUM,
                    "first_before": [int(self._first[ia, ib]), int(self._first[ib, ia])],
                    "frequencies": {RELATIONS[r].value: float(row[r]) * WEIGHT_QUANTUM for r in np.flatnonzero(row)},
                })
        return {
            "format": MODEL_FORMAT,
            "margin": self.margin,
            "demonstrations": self._count,
            "total_weight": self.total_weight,
            "actions": [{"name": a, "support": self.support(a)} for a in names],
            "edges": edges,
            "forbidden": [
                {"from": a, "relation": RELATIONS[r].value, "to": b} for a, r, b in sorted(self._forbidden)
            ],
        }

    def dumps(self) -> str:
        """The model file's text (what :meth:`save` writes)."""
        return json.dumps(self.to_dict(), indent=1) + "\n"

    def save(self, path: str | pathlib.Path) -> None:
        """Write the model as JSON, atomically: a crash mid-save leaves the old file whole."""
        write_atomic(path, self.dumps())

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
        doc = _Document(d, where)
        model = cls(doc.margin)
        ids = model._ids(name for name, _ in doc.actions)
        for i, (_, support) in zip(ids, doc.actions):
            model._together[i, i] = support
        for a, b, together, first, freq in doc.edges:
            ia, ib = model._index[a], model._index[b]
            model._together[ia, ib] = model._together[ib, ia] = together
            model._first[ia, ib], model._first[ib, ia] = first
            for r, value in freq.items():
                model._freq[ia, ib, r] = model._freq[ib, ia, INVERSE_INDEX[r]] = value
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
        data = read_json(path, "model", ModelError)
        return cls.from_dict(data, str(path))


@functools.lru_cache(maxsize=256)
def _upper_pairs(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs i < j of ``size`` segments (cached: demonstrations repeat their sizes)."""
    return np.triu_indices(size, k=1)


def _units(value: float) -> int:
    """A checked weight in fixed-point units."""
    return int(round(value / WEIGHT_QUANTUM))


_MODEL_KEYS = ("format", "margin", "actions", "edges", "demonstrations", "total_weight")
_RELATION_NAMES = tuple(r.value for r in RELATIONS)


class _Document:
    """The checked content of a ``ttm-model/1`` document, in fixed-point units.

    Besides the form of every field it checks what a model written by :meth:`TemporalTaskModel.save` always
    satisfies, so that a tampered or corrupted file is refused: a support at most the total weight,
    ``together`` at most both supports, ``first_before`` counts at most the number of demonstrations,
    forbidden rules between two different actions.

    Raises:
        ModelError: ``"<file>: <item>: <reason>"``.
    """

    def __init__(self, d: dict, where: str):
        item = "the document"
        try:
            fields(d, _MODEL_KEYS, ("forbidden",))
            self.margin = number(d["margin"], "'margin'", 0, MAX_MARGIN)
            self.count = number(d["demonstrations"], "'demonstrations'", 0, 2**53, integer=True)
            total = number(d["total_weight"], "'total_weight'", 0, min(MAX_TOTAL_WEIGHT, self.count * MAX_WEIGHT))
            self.total = _units(total)
            self.actions: list[tuple[str, int]] = []
            support: dict[str, int] = {}
            for k, a in enumerate(array(d["actions"], "'actions'")):
                item = f"action {k}"
                fields(a, ("name", "support"))
                name = checked_name(a["name"], "'name'", spaces=True)
                item = f"action {k} ({name!r})"
                if name in support:
                    raise Invalid("listed twice")
                support[name] = _units(number(a["support"], "'support'", 0, total))
                self.actions.append((name, support[name]))
            self.edges: list[tuple[str, str, int, tuple[int, int], dict[int, int]]] = []
            seen: set[frozenset[str]] = set()
            self.peak = 0
            for k, e in enumerate(array(d["edges"], "'edges'")):
                item = f"edge {k}"
                fields(e, ("from", "to", "together", "first_before", "frequencies"))
                a, b = (self._action(e[key], key, support) for key in ("from", "to"))
                item = f"edge {k} ({a!r} -> {b!r})"
                if a == b or frozenset((a, b)) in seen:
                    raise Invalid("an edge joins two different actions, once per pair")
                seen.add(frozenset((a, b)))
                together = _units(number(e["together"], "'together'", WEIGHT_QUANTUM / 2, total))
                if together > min(support[a], support[b]):
                    raise Invalid(f"'together' ({e['together']}) exceeds the support of {a!r} or {b!r}")
                first = array(e["first_before"], "'first_before'", 2)
                first = tuple(number(v, "a 'first_before' count", 0, self.count, integer=True) for v in first)
                if sum(first) > self.count:
                    raise Invalid(f"'first_before' counts {list(first)} exceed the {self.count} demonstrations")
                freq = {}
                for rel, value in fields(e["frequencies"], (), _RELATION_NAMES, "an object of relation -> frequency").items():
                    freq[parse_relation(rel).index] = units = _units(number(value, f"frequency {rel!r}", 0, MAX_FREQUENCY))
                    self.peak = max(self.peak, units)
                self.edges.append((a, b, together, first, freq))  # type: ignore[arg-type]
            self.forbidden: set[tuple[str, int, str]] = set()
            for k, f in enumerate(array(d.get("forbidden", []), "'forbidden'")):
                item = f"forbidden rule {k}"
                fields(f, ("from", "relation", "to"))
                a, b = (checked_name(f[key], repr(key), spaces=True) for key in ("from", "to"))
                if a == b:
                    raise Invalid(f"a rule relates two different actions, got {a!r} twice")
                relation = f["relation"]
                if not isinstance(relation, str) or relation not in _RELATION_NAMES:
                    raise Invalid(f"unknown relation {shown(relation)} (known: {', '.join(_RELATION_NAMES)})")
                self.forbidden.add((a, parse_relation(relation).index, b))
        except Invalid as e:
            raise ModelError(f"{where}{item}: {e}") from None

    @staticmethod
    def _action(value: Any, key: str, support: dict[str, int]) -> str:
        name = checked_name(value, repr(key), spaces=True)
        if name not in support:
            raise Invalid(f"{key!r} names an unknown action {shown(name)}")
        return name
