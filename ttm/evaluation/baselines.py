"""The baselines (version space, naive), over per-demonstration relation arrays in one action vocabulary."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ttm.allen import DEFAULT_MARGIN, RELATIONS
from ttm.demonstration import Demonstration
from ttm.evaluation.scoring import Constraint
from ttm.model import TemporalTaskModel


@dataclass(frozen=True)
class Observations:
    """What each demonstration shows, over the actions of all of them.

    Attributes:
        actions: the vocabulary, sorted.
        counts: (demos, n, n, 13) weighted relation frequencies of each demonstration on its own (the
            model's counting: a one-demonstration :class:`TemporalTaskModel`).
    """

    actions: tuple[str, ...]
    counts: np.ndarray

    @classmethod
    def of(cls, demos: Sequence[Demonstration], margin: float = DEFAULT_MARGIN) -> "Observations":
        actions = tuple(sorted({a for d in demos for a in d.actions}))
        index = {a: i for i, a in enumerate(actions)}
        counts = np.zeros((len(demos), len(actions), len(actions), len(RELATIONS)))
        for k, d in enumerate(demos):
            m = TemporalTaskModel(margin)
            m.add(d)
            arr = m.arrays()
            ix = [index[a] for a in arr.actions]
            counts[k][np.ix_(ix, ix)] = arr.frequencies
        return cls(actions, counts)

    def to_constraints(self, relation_of: np.ndarray) -> frozenset[Constraint]:
        """Constraints from an (n, n) array of relation indices of i to j (negative: none), upper triangle."""
        i, j = np.nonzero(np.triu(relation_of >= 0, 1))
        return frozenset((self.actions[a], RELATIONS[relation_of[a, b]], self.actions[b]) for a, b in zip(i, j))


UNSEEN, DROPPED = -1, -2


def version_space_update(state: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """One demonstration's update of the version space (an (n, n) array: relation index, UNSEEN or DROPPED).

    Args:
        state: the hypotheses so far.
        counts: (n, n, 13) relation frequencies of the new demonstration alone.
    """
    shown = (counts > 0).sum(axis=2)
    seen_now = np.where(shown == 1, np.argmax(counts, axis=2), np.where(shown > 1, DROPPED, UNSEEN))
    return np.where(state == UNSEEN, seen_now, np.where((seen_now == UNSEEN) | (seen_now == state), state, DROPPED))


def naive_relations(counts: np.ndarray) -> np.ndarray:
    """The most frequent relation of every observed pair ((n, n) relation indices, -1 unobserved)."""
    return np.where(counts.sum(axis=2) > 0, np.argmax(counts, axis=2), -1)
