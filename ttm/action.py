"""An action: a verb and the object it handles (paper, Section IV-A: "an action is verb + object").

Every file format writes an action as one name, ``"verb object"`` (``"pour milk"``), or the verb alone
for an action without an object (``"idle"``); :meth:`Action.parse` reads that name back and ``str()``
writes it, so the formats hold names while the code handles typed actions.
"""

from __future__ import annotations

import functools
from collections import Counter
from dataclasses import dataclass
from typing import Iterable


@functools.total_ordering
@dataclass(frozen=True)
class Action:
    """A verb and its object (None for a verb-only label), frozen, hashable, ordered like their names.

    Attributes:
        verb: what is done (``"pour"``), a non-empty word without spaces.
        object: what it is done to (``"milk"``), or None.

    Raises:
        ValueError: for an empty verb or one with a space (its name would not read back), or an empty
            object.

    Example:
        >>> Action.parse("pour milk")
        Action(verb='pour', object='milk')
        >>> str(Action("idle"))
        'idle'
    """

    verb: str
    object: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.verb, str) or not self.verb or " " in self.verb:
            raise ValueError(f"an action's verb is a non-empty word without spaces, got {self.verb!r}")
        if self.object is not None and (not isinstance(self.object, str) or not self.object):
            raise ValueError(f"an action's object is a non-empty name or None, got {self.object!r}")

    @classmethod
    def parse(cls, name: str) -> "Action":
        """The action named ``name``: ``"lift soy_milk"`` -> ``Action("lift", "soy_milk")``, ``"idle"`` ->
        ``Action("idle")`` (the object is everything after the first space).

        Actions are frozen, so one is made per name and reused (inference parses every name of a
        component at each run)."""
        return _parse(cls, name)

    def __str__(self) -> str:
        return action_name(self.verb, self.object)

    def __lt__(self, other: object) -> bool:
        if not isinstance(other, Action):
            return NotImplemented
        return (self.verb, self.object or "") < (other.verb, other.object or "")


@functools.lru_cache(maxsize=65_536)
def _parse(cls: type[Action], name: str) -> Action:
    verb, _, obj = name.partition(" ")
    return cls(verb, obj or None)


def action_name(verb: str, obj: str | None) -> str:
    """The written name of an action: ``"lift soy_milk"``, or just the verb without an object (what
    ``str(Action(verb, obj))`` gives, without checking: for the readers' already checked fields)."""
    return f"{verb} {obj}" if obj else verb


def main_object(actions: Iterable[Action]) -> str | None:
    """The object most of ``actions`` handle (ties: the first by name), or None when none has an object."""
    objects = Counter(a.object for a in actions if a.object)
    return min(objects, key=lambda o: (-objects[o], o)) if objects else None
