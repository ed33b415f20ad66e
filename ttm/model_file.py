"""The ``ttm-model/1`` document: what a model file must hold, checked as it is read."""

from __future__ import annotations

from typing import Any

from ttm.allen import MAX_MARGIN, RELATIONS, parse_relation
from ttm.counts import MAX_FREQUENCY, MAX_TOTAL_WEIGHT, WEIGHT_QUANTUM, units
from ttm.demonstration import MAX_WEIGHT
from ttm.errors import ModelError
from ttm.files import Invalid, array, fields, name as checked_name, number, shown

MODEL_FORMAT = "ttm-model/1"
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
            self.total = units(total)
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
