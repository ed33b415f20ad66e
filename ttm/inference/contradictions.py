"""Step 1 of inference: the supported actions, and which precedences survive (contradictory ones are removed)."""

from __future__ import annotations

import functools

import numpy as np

from ttm.action import Action
from ttm.allen import RELATIONS, Relation
from ttm.inference.concurrency import CONCURRENCY_GROUPS
from ttm.inference.params import InferenceParams
from ttm.model import ModelArrays
from ttm.trace import Precedences

B, M = Relation.BEFORE.index, Relation.MEETS.index
_CONCURRENT = np.array([r.index for group in CONCURRENCY_GROUPS for r in group])
"""The concurrent relations, in step 3's order: the first of the largest is a pair's predominant one."""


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
    per = np.moveaxis(a.frequencies, 2, 0)  # (13, n, n), contiguous per relation in a model's snapshot
    if order == list(range(len(a.actions))):  # already in name order (a model's components are)
        together, first = a.together.view(), a.first_before.astype(float)
    else:
        ix = np.ix_(order, order)
        per, together, first = per[np.ix_(range(len(RELATIONS)), order, order)], a.together[ix], a.first_before[ix].astype(float)
    f = np.moveaxis(per, 0, 2)
    prec = per[B] + per[M]
    both = prec + prec.T
    minority = np.divide(np.minimum(prec, prec.T), both, out=np.zeros_like(both), where=both > 0)
    total = _relation_sum(per)
    # Dividing by the positive ``together`` keeps the order of a pair's relations, so the predominant
    # concurrent relation (the first of the largest, as argmax) is found on the frequencies, and only for
    # the pairs observed concurrent at all (the others would take the first relation at share 0).
    most = functools.reduce(np.maximum, (per[r] for r in _CONCURRENT))
    best = np.full(most.shape, _CONCURRENT[0])
    ci, cj = np.nonzero(most > 0)
    best[ci, cj] = _CONCURRENT[np.argmax(f[ci, cj][:, _CONCURRENT], axis=1)]
    shown = together > 0
    concurrent_share = np.divide(most, together, out=np.zeros_like(together), where=shown)
    mostly = (both > 0) & (both >= p.precedence_share * total) & ~(concurrent_share > p.dominance)
    return Precedences(
        actions=names,
        objects=tuple(Action.parse(n).object for n in names),
        left_out=left_out,
        forbidden=a.forbidden,
        frequencies=f,
        together=together,
        first_before=first,
        precedes=prec,
        precedence_share=np.divide(prec, total, out=np.zeros_like(total), where=total > 0),
        meets_share=np.divide(per[M], together, out=np.zeros_like(together), where=shown),
        concurrent=best,
        concurrent_share=concurrent_share,
        mostly=mostly,
        removed=mostly & (minority >= p.contradiction),
    )


def _relation_sum(per: np.ndarray) -> np.ndarray:
    """Each pair's total over its 13 relations, added in the order of numpy's pairwise sum over a
    pair's row (eight partial sums, then the other five in turn): the same floats as
    ``frequencies.sum(axis=2)``, bit for bit, from the relation-major layout without a strided pass."""
    total = ((per[0] + per[1]) + (per[2] + per[3])) + ((per[4] + per[5]) + (per[6] + per[7]))
    for r in range(8, len(per)):
        total += per[r]
    return total
