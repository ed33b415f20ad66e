"""Inference of subtasks and their temporal constraints from a temporal task model (paper, Section IV-D).

The paper's five steps (its Fig. 2) are five plain functions over frozen inputs, each returning a frozen
result, networkx style; the model is never changed:

1. :func:`remove_contradictions` -> :class:`Precedences`: a pair observed mostly as precedence
   (before/meets and their inverses) whose minority direction reaches ``contradiction`` of its precedence
   observations is unordered (a pair predominantly concurrent in the demonstrations showing both is not
   a precedence pair);
2. :func:`execution_threads` -> :class:`Threads`: chains of predominant ``meets`` between actions on the
   same object (or both without an object);
3. :func:`fix_concurrency` -> :class:`FixedRelations`: ``equals``, then ``starts``/``finishes``, then
   ``during``/``overlaps`` (with their inverses), each fixed only when it keeps the fixed network path
   consistent (:mod:`ttm.consistency`);
4. :func:`split_subtasks` -> :class:`Subtasks`: the weakly connected components of the fixed relations;
   a component with more than two threads collapsed at a shared action and is split along it;
5. :func:`order_subtasks` -> :class:`SubtaskOrder`: A before B when every action pair across them is
   predominantly before.

:func:`infer` chains them and returns the :class:`~ttm.structure.TaskStructure`; :func:`infer_with_trace`
also returns the :class:`InferenceTrace` of every step's result, which :func:`explain` reads.

Modules: :mod:`~ttm.inference.params` (the thresholds), one module per step
(:mod:`~ttm.inference.contradictions`, :mod:`~ttm.inference.threads`, :mod:`~ttm.inference.concurrency`,
:mod:`~ttm.inference.split`, :mod:`~ttm.inference.order`), :mod:`~ttm.inference.network` (the
path-consistent network steps 2 and 3 fix relations in), :mod:`~ttm.inference.result` (the
:class:`~ttm.structure.TaskStructure` from the steps' results) and :mod:`~ttm.inference.run` (the chain,
and ``explain``).

"Predominantly" is measured against the weight of the demonstrations that show both actions, not against
all observations of the pair, so that an action that recurs (one ``hold bowl`` per pouring subtask) keeps
its concurrency with each partner instead of being drowned by its before/after with the other
occurrences. Pairs that involve an action shared by several subtasks carry pooled relations and are left
out of step 5.
"""

from ttm.inference.concurrency import CONCURRENCY_GROUPS, fix_concurrency
from ttm.inference.contradictions import remove_contradictions
from ttm.inference.order import order_subtasks
from ttm.inference.params import InferenceParams
from ttm.inference.run import explain, infer, infer_with_trace
from ttm.inference.split import split_subtasks
from ttm.inference.threads import execution_threads
from ttm.trace import (
    ComponentTrace, FixedRelations, InferenceTrace, Network, Precedences, SubtaskOrder, Subtasks, Threads,
)

__all__ = [
    "CONCURRENCY_GROUPS", "ComponentTrace", "FixedRelations", "InferenceParams", "InferenceTrace", "Network",
    "Precedences", "SubtaskOrder", "Subtasks", "Threads", "execution_threads", "explain", "fix_concurrency",
    "infer", "infer_with_trace", "order_subtasks", "remove_contradictions", "split_subtasks",
]
