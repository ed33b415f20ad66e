"""Step 3 of inference: fix the predominant concurrent relations, tightest first, while they stay path consistent."""

from __future__ import annotations

import numpy as np

from ttm.allen import RELATIONS, Relation
from ttm.inference.network import NetworkFixer
from ttm.inference.params import InferenceParams
from ttm.trace import FixedRelations, Precedences, Threads

CONCURRENCY_GROUPS: tuple[tuple[Relation, ...], ...] = (
    (Relation.EQUALS,),
    (Relation.STARTS, Relation.FINISHES, Relation.STARTED_BY, Relation.FINISHED_BY),
    (Relation.DURING, Relation.OVERLAPS, Relation.CONTAINS, Relation.OVERLAPPED_BY),
)
"""Step 3 fixes these groups in this order: tighter coupling first (equals over starts)."""


def fix_concurrency(pre: Precedences, threads: Threads, params: InferenceParams = InferenceParams()) -> FixedRelations:
    """Step 3: fix each pair's predominant concurrent relation, tightest group first, strongest first.

    A relation is fixed only if the networks of the components it joins stay path consistent with what
    was fixed before (incremental PC-2); otherwise it is ``discarded``.
    """
    best, share = pre.concurrent, pre.concurrent_share
    network = NetworkFixer.thaw(threads.network)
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
