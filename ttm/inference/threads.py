"""Step 2 of inference: execution threads, chains of predominant ``meets`` between actions on one object."""

from __future__ import annotations

from types import MappingProxyType
from typing import Mapping

import numpy as np

from ttm.allen import Relation
from ttm.inference.network import NetworkFixer
from ttm.inference.params import InferenceParams
from ttm.trace import Precedences, Threads

M, MB = Relation.MEETS.index, Relation.MET_BY.index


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
    network = NetworkFixer(len(pre.actions))
    for i, j in sorted(zip(*np.nonzero(cand)), key=lambda e: (-meets[e], e)):
        i, j = int(i), int(j)
        if i in succ or j in pred or _last(succ, j) == i:
            continue
        succ[i], pred[j] = j, i
        network.fix(i, j, Relation.MEETS)  # a chain of meets is always consistent
    return Threads(MappingProxyType(succ), MappingProxyType(pred), network.freeze())


def _last(succ: Mapping[int, int], i: int) -> int:
    """The last action of the thread that continues from ``i`` (closing i -> j makes a cycle when it is i)."""
    while i in succ:
        i = succ[i]
    return i
