"""The ``ttm-model/1`` document: what a model file must hold, checked as it is read; and its text.

A model file is ``json.dumps(document, indent=1)``. Its edges (one per action pair shown together, often
millions) are written and read as columns (:class:`Edges`), never as one Python object each:

- :func:`document_text` writes the text in chunks, the numbers of a chunk formatted once per distinct value;
- :func:`read_edges` reads the edges of a file laid out exactly so (as :meth:`TemporalTaskModel.save` writes
  it) with one regular expression per chunk, and checks them as :class:`ModelDocument` does, on arrays.
  Any other layout, or anything it would refuse, goes to :class:`ModelDocument`, which names the item at
  fault: the two readers accept the same files and give the same model.
"""

from __future__ import annotations

import itertools
import json
import re
from dataclasses import dataclass
from typing import Any, Iterator

import numpy as np

from ttm.allen import MAX_MARGIN, RELATIONS, parse_relation
from ttm.counts import MAX_FREQUENCY, MAX_TOTAL_WEIGHT, WEIGHT_QUANTUM, units
from ttm.demonstration import MAX_WEIGHT
from ttm.errors import InputError, ModelError
from ttm.files import MAX_BYTES, Invalid, array, fields, name as checked_name, number, parse_json, shown

MODEL_FORMAT = "ttm-model/1"
MAX_MODEL_BYTES = 4 * MAX_BYTES
"""The largest model file read (1 GiB, about 6.5 million edges): only in the layout that ``save`` writes,
read as columns; a model in another layout is read as a JSON document, up to :data:`ttm.files.MAX_BYTES`."""
_MODEL_KEYS = ("format", "margin", "actions", "edges", "demonstrations", "total_weight")
_RELATION_NAMES = tuple(r.value for r in RELATIONS)


class ModelDocument:
    """The checked content of a ``ttm-model/1`` document, in fixed-point units.

    Besides the form of every field it checks what a model written by :meth:`TemporalTaskModel.save` always
    satisfies, so that a tampered or corrupted file is refused: a support at most the total weight,
    ``together`` at most both supports, an edge's frequencies summing to at least ``together`` (unless a
    forbidden rule zeroed one of them), ``first_before`` counts at most the number of demonstrations,
    forbidden rules between two different actions. A frequency above ``together`` is no error: an action
    that recurs in a demonstration relates each of its occurrences (the KIT takes: 59 of 267 edges).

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
            self.total, self.total_weight = units(total), float(total)
            self.actions: list[tuple[str, int]] = []
            support: dict[str, int] = {}
            for k, a in enumerate(array(d["actions"], "'actions'")):
                item = f"action {k}"
                fields(a, ("name", "support"))
                name = checked_name(a["name"], "'name'", spaces=True)
                item = f"action {k} ({name!r})"
                if name in support:
                    raise Invalid("listed twice")
                support[name] = units(number(a["support"], "'support'", 0, total))
                self.actions.append((name, support[name]))
            self.edges: list[tuple[str, str, int, tuple[int, int], dict[int, int]]] = []
            seen: set[frozenset[str]] = set()
            short: list[int] = []  # edges whose frequencies sum to less than together
            self.peak = 0
            for k, e in enumerate(array(d["edges"], "'edges'")):
                item = f"edge {k}"
                fields(e, ("from", "to", "together", "first_before", "frequencies"))
                a, b = (self._action(e[key], key, support) for key in ("from", "to"))
                item = f"edge {k} ({a!r} -> {b!r})"
                if a == b or frozenset((a, b)) in seen:
                    raise Invalid("an edge joins two different actions, once per pair")
                seen.add(frozenset((a, b)))
                together = units(number(e["together"], "'together'", WEIGHT_QUANTUM / 2, total))
                if together > min(support[a], support[b]):
                    raise Invalid(f"'together' ({e['together']}) exceeds the support of {a!r} or {b!r}")
                first = array(e["first_before"], "'first_before'", 2)
                first = tuple(number(v, "a 'first_before' count", 0, self.count, integer=True) for v in first)
                if sum(first) > self.count:
                    raise Invalid(f"'first_before' counts {list(first)} exceed the {self.count} demonstrations")
                freq = {}
                for rel, value in fields(e["frequencies"], (), _RELATION_NAMES, "an object of relation -> frequency").items():
                    freq[parse_relation(rel).index] = fixed = units(number(value, f"frequency {rel!r}", 0, MAX_FREQUENCY))
                    self.peak = max(self.peak, fixed)
                self.edges.append((a, b, together, first, freq))  # type: ignore[arg-type]
                if sum(freq.values()) < together:
                    short.append(k)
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
            # Each demonstration that shows both actions relates at least one pair of their segments
            # with its weight, so an edge's frequencies sum to at least together; more when an action
            # recurs (one frequency may then exceed together too), less only where a rule zeroed one.
            ruled = {frozenset((a, b)) for a, _, b in self.forbidden}
            for k in short:
                a, b, together, _, freq = self.edges[k]
                if frozenset((a, b)) not in ruled:
                    item = f"edge {k} ({a!r} -> {b!r})"
                    raise Invalid(f"its frequencies sum to {sum(freq.values()) * WEIGHT_QUANTUM:g}, less than 'together' "
                                  f"({together * WEIGHT_QUANTUM:g}): every demonstration showing both relates them")
        except Invalid as e:
            raise ModelError(f"{where}{item}: {e}") from None

    @staticmethod
    def _action(value: Any, key: str, support: dict[str, int]) -> str:
        name = checked_name(value, repr(key), spaces=True)
        if name not in support:
            raise Invalid(f"{key!r} names an unknown action {shown(name)}")
        return name


# --------------------------------------------------------------------------------------------------
# Edges as columns: writing and reading the text
# --------------------------------------------------------------------------------------------------

_CHUNK_EDGES = 65_536
"""Edges formatted (or parsed) per chunk: bounds the memory of writing and reading a large model."""


@dataclass(frozen=True)
class Edges:
    """A model's edges in file order, as columns (fixed-point units where the file has weights).

    Attributes:
        source: (E,) the index of each edge's ``from`` action in the document's ``actions``.
        target: (E,) the same for ``to``.
        together: (E,) int64 units.
        first: (E, 2) int64, the edge's ``first_before`` counts.
        freq_edge: (F,) the edge of each written frequency, ascending (relations ascending within an edge).
        freq_relation: (F,) its relation's index in :data:`ttm.allen.RELATIONS`.
        freq_value: (F,) int64 units.
    """

    source: np.ndarray
    target: np.ndarray
    together: np.ndarray
    first: np.ndarray
    freq_edge: np.ndarray
    freq_relation: np.ndarray
    freq_value: np.ndarray


def document_text(margin: float, count: int, total: int, actions: list[tuple[str, int]], edges: Edges,
                  forbidden: list[tuple[str, int, str]]) -> Iterator[str]:
    """The text of the ``ttm-model/1`` document, in chunks: exactly ``json.dumps(document, indent=1) + "\\n"``.

    Args:
        margin, count, total: the margin (s), the number of demonstrations, the total weight (units).
        actions: ``(name, support units)``, sorted by name; ``edges`` index them.
        forbidden: ``(a, relation index, b)``, sorted.
    """
    head = {"format": MODEL_FORMAT, "margin": margin, "demonstrations": count, "total_weight": total * WEIGHT_QUANTUM,
            "actions": [{"name": a, "support": support * WEIGHT_QUANTUM} for a, support in actions]}
    yield json.dumps(head, indent=1)[:-2] + ',\n "edges": '
    if not len(edges.source):
        yield "[]"
    else:
        yield "[\n"
        names = np.array([json.dumps(a) for a, _ in actions] or [""], dtype=object)
        for start in range(0, len(edges.source), _CHUNK_EDGES):
            yield _edge_text(edges, names, start, min(start + _CHUNK_EDGES, len(edges.source)))
        yield "\n ]"
    rules = [{"from": a, "relation": RELATIONS[r].value, "to": b} for a, r, b in forbidden]
    yield ',\n "forbidden": ' + json.dumps(rules, indent=1).replace("\n", "\n ") + "\n}\n"


_REL_FIRST = np.array([f'\n    "{r.value}": ' for r in RELATIONS], dtype=object)
_REL_NEXT = np.array([f',\n    "{r.value}": ' for r in RELATIONS], dtype=object)
_FIXED = 12
"""Tokens per edge besides its frequencies (two tokens each)."""


def _edge_text(edges: Edges, names: np.ndarray, a: int, b: int) -> str:
    """Edges ``a:b`` as ``json.dumps`` lays them out at indent 1, joined by ``",\\n"``: the text is built
    as one array of tokens (constant pieces, names, numbers formatted once per distinct value) and joined."""
    f0, f1 = np.searchsorted(edges.freq_edge, [a, b])
    edge, relation = edges.freq_edge[f0:f1] - a, edges.freq_relation[f0:f1]
    m = b - a
    per_edge = np.bincount(edge, minlength=m)
    before = np.cumsum(per_edge) - per_edge  # frequencies of the chunk before each edge
    at = np.arange(m) * _FIXED + 2 * before
    tokens = np.empty(m * _FIXED + 2 * (f1 - f0), dtype=object)
    tokens[at] = ',\n  {\n   "from": '
    if a == 0:
        tokens[0] = '  {\n   "from": '
    tokens[at + 1] = names[edges.source[a:b]]
    tokens[at + 2] = ',\n   "to": '
    tokens[at + 3] = names[edges.target[a:b]]
    tokens[at + 4] = ',\n   "together": '
    tokens[at + 5] = _weights(edges.together[a:b])
    tokens[at + 6] = ',\n   "first_before": [\n    '
    tokens[at + 7] = _integers(edges.first[a:b, 0])
    tokens[at + 8] = ',\n    '
    tokens[at + 9] = _integers(edges.first[a:b, 1])
    tokens[at + 10] = '\n   ],\n   "frequencies": {'
    rank = np.arange(f1 - f0) - before[edge]  # a frequency's place within its edge
    where = at[edge] + 11 + 2 * rank
    tokens[where] = np.where(rank == 0, _REL_FIRST[relation], _REL_NEXT[relation])
    tokens[where + 1] = _weights(edges.freq_value[f0:f1])
    tokens[at + 11 + 2 * per_edge] = np.where(per_edge > 0, "\n   }\n  }", "}\n  }")
    return "".join(tokens.tolist())


def _weights(values: np.ndarray) -> np.ndarray:
    """``repr`` of each fixed-point value as a float (what ``json.dumps`` writes), once per distinct value."""
    distinct, inverse = np.unique(values, return_inverse=True)
    return np.array([repr(float(v) * WEIGHT_QUANTUM) for v in distinct.tolist()], dtype=object)[inverse]


def _integers(values: np.ndarray) -> np.ndarray:
    distinct, inverse = np.unique(values, return_inverse=True)
    return np.array([str(v) for v in distinct.tolist()], dtype=object)[inverse]


_STRING = rb'"[\x20\x21\x23-\x5b\x5d-\x7e]*(?:\\[\x20-\x7e][\x20\x21\x23-\x5b\x5d-\x7e]*)*"'
"""A JSON string as ``json.dumps`` writes it (ASCII; a name must match an action's text exactly)."""
_FLOAT = rb'-?(?:0|[1-9][0-9]*)(?:\.[0-9]+(?:[eE][-+]?[0-9]+)?|[eE][-+]?[0-9]+)'
"""A JSON number with a fraction or an exponent, as ``repr`` writes floats (an integer is read as a document)."""
_COUNT = rb'0|[1-9][0-9]{0,15}'
_EDGE = re.compile(
    rb'  \{\n   "from": (' + _STRING + rb'),\n   "to": (' + _STRING + rb'),\n   "together": (' + _FLOAT
    + rb'),\n   "first_before": \[\n    (' + _COUNT + rb'),\n    (' + _COUNT + rb')\n   \],\n   "frequencies": \{('
    + rb'(?:\n    "[a-z_]+": ' + _FLOAT + rb')(?:,\n    "[a-z_]+": ' + _FLOAT + rb')*\n   |)\}\n  \}(?:,\n|\Z)')
_EDGE_FIXED = len(b'  {\n   "from": ,\n   "to": ,\n   "together": ,\n   "first_before": [\n    ,\n    \n   ],\n   '
                  b'"frequencies": {}\n  }')
_FREQUENCY = re.compile(rb'\n    "([a-z_]+)": (' + _FLOAT + rb')')
_RELATION_INDEX = {r.value.encode(): r.index for r in RELATIONS}
_EDGES_START, _EDGES_END, _EDGE_END = b'\n "edges": [\n', b'\n ]', b'\n  },\n  {\n'


def read_edges(data: bytes, where: str) -> tuple[ModelDocument, Edges] | None:
    """The document of ``data`` with its edges as columns (``doc.edges`` empty), when ``data`` is laid
    out as :func:`document_text` writes it and :class:`ModelDocument` would accept it; otherwise None."""
    start = data.find(_EDGES_START)
    end = data.find(_EDGES_END, start + len(_EDGES_START) - 1) if start >= 0 else -1
    if end < 0:
        return None
    try:
        doc = ModelDocument(parse_json((data[:start] + b'\n "edges": []' + data[end + 3:]).decode("utf-8"), where), where)
    except (InputError, UnicodeDecodeError):
        return None
    if doc.edges:
        return None
    encoded = {json.dumps(a).encode(): k for k, (a, _) in enumerate(doc.actions)}
    parts: list[tuple[np.ndarray, ...]] = []
    at, end_at, step = start + len(_EDGES_START), end, _CHUNK_EDGES * 160
    while at < end_at:
        cut = data.find(_EDGE_END, min(at + step, end_at), end_at) if at + step < end_at else -1
        stop = end_at if cut < 0 else cut + 4
        columns = _parse_edges(data[at:stop], encoded)
        if columns is None:
            return None
        parts.append(columns)
        at = stop + 2  # past the ",\n" between two edges
    if not parts:
        return None
    offsets = np.cumsum([0] + [len(p[0]) for p in parts])[:-1]
    source, target, together, first, freq_edge, relation, value = (np.concatenate(c) for c in zip(*parts))
    freq_edge = freq_edge + np.repeat(offsets, [len(p[4]) for p in parts])
    edges = _checked(doc, source, target, together, first.reshape(-1, 2), freq_edge, relation, value)
    return None if edges is None else (doc, edges)


def _checked(doc: ModelDocument, source, target, together, first, freq_edge, relation, value) -> Edges | None:
    """The edges in units, if :class:`ModelDocument` would accept them (its checks, on arrays); else None."""
    support = np.array([s for _, s in doc.actions], dtype=np.int64)
    pair = np.minimum(source, target) * len(support) + np.maximum(source, target)
    if (source == target).any() or _repeats(pair):
        return None
    if not (np.isfinite(together).all() and (together >= WEIGHT_QUANTUM / 2).all() and (together <= doc.total_weight).all()):
        return None
    together = np.rint(together / WEIGHT_QUANTUM).astype(np.int64)  # units(): round half to even, as round()
    if (together > np.minimum(support[source], support[target])).any():
        return None
    if (first > doc.count).any() or (first.sum(axis=1) > doc.count).any():
        return None
    if not (np.isfinite(value).all() and (value >= 0).all() and (value <= MAX_FREQUENCY).all()):
        return None
    key = freq_edge * len(RELATIONS) + relation
    if _repeats(key):  # a relation twice in one edge: a duplicate key
        return None
    value = np.rint(value / WEIGHT_QUANTUM).astype(np.int64)
    sums = np.zeros(len(source), dtype=np.int64)
    np.add.at(sums, freq_edge, np.minimum(value, 2**53))  # exact: below together or not is all that counts
    short = np.flatnonzero(sums < together)
    if len(short):
        ruled = {frozenset((a, b)) for a, _, b in doc.forbidden}
        names = [a for a, _ in doc.actions]
        if any(frozenset((names[source[k]], names[target[k]])) not in ruled for k in short.tolist()):
            return None
    doc.peak = max(doc.peak, int(value.max()) if len(value) else 0)
    return Edges(source, target, together, first, freq_edge, relation, value)


def _parse_edges(text: bytes, encoded: dict[bytes, int]) -> tuple[np.ndarray, ...] | None:
    """The columns of the edges in ``text`` (edges joined by ``",\\n"``), or None for any other text."""
    rows = _EDGE.findall(text)
    if not rows:
        return None
    source, target, together, first0, first1, freq = zip(*rows)
    m = len(rows)
    size = sum(map(len, source)) + sum(map(len, target)) + sum(map(len, together)) + sum(map(len, first0)) \
        + sum(map(len, first1)) + sum(map(len, freq)) + m * _EDGE_FIXED + 2 * (m - 1)
    if size != len(text):  # the matches must tile the text: nothing skipped between them
        return None
    try:
        ids = [np.fromiter(map(encoded.__getitem__, col), np.int64, m) for col in (source, target)]
    except KeyError:
        return None
    per_edge = np.fromiter(map(bytes.count, freq, itertools.repeat(b'\n    "')), np.int64, m)
    entries = _FREQUENCY.findall(b"".join(freq))
    if len(entries) != int(per_edge.sum()):
        return None
    relations, values = zip(*entries) if entries else ((), ())
    try:
        relation = np.fromiter(map(_RELATION_INDEX.__getitem__, relations), np.int64, len(entries))
    except KeyError:
        return None
    first = np.stack([np.fromiter(map(int, first0), np.int64, m), np.fromiter(map(int, first1), np.int64, m)], axis=1)
    return (ids[0], ids[1], np.fromiter(map(float, together), float, m), first.ravel(),
            np.repeat(np.arange(m), per_edge), relation, np.fromiter(map(float, values), float, len(entries)))


def _repeats(keys: np.ndarray) -> bool:
    """Whether a key occurs twice (a sort: ``np.unique`` is far slower on millions of keys)."""
    keys = np.sort(keys)
    return bool((keys[1:] == keys[:-1]).any())
