"""The chain of the five steps: :func:`infer`, :func:`infer_with_trace`, and :func:`explain` over its trace."""

from __future__ import annotations

from ttm.errors import InputError
from ttm.inference.concurrency import fix_concurrency
from ttm.inference.contradictions import remove_contradictions
from ttm.inference.order import order_subtasks
from ttm.inference.params import InferenceParams
from ttm.inference.result import task_structure
from ttm.inference.split import split_subtasks
from ttm.inference.threads import execution_threads
from ttm.model import ModelArrays, TemporalTaskModel
from ttm.structure import TaskStructure
from ttm.trace import ComponentTrace, InferenceTrace, explanation


def infer(model: TemporalTaskModel | ModelArrays, params: InferenceParams | None = None, **overrides: float) -> TaskStructure:
    """Subtasks and their intra- and inter-subtask temporal constraints, by the paper's five steps.

    Args:
        model: a model (or a snapshot of one); it is not changed.
        params: the thresholds (defaults when omitted).
        **overrides: overrides of :class:`InferenceParams` fields (``infer(model, support=0.2)``).

    Raises:
        InputError: for an unknown parameter or a value out of range.
    """
    return infer_with_trace(model, params, **overrides)[0]


def infer_with_trace(
    model: TemporalTaskModel | ModelArrays, params: InferenceParams | None = None, **overrides: float
) -> tuple[TaskStructure, InferenceTrace]:
    """:func:`infer`, and the :class:`InferenceTrace` of every step's result (for :func:`explain`).

    A model runs the five steps once per group of actions shown together (its :meth:`components`), so
    memory and time follow those groups; a snapshot (:class:`ModelArrays`) runs them once over it all.
    """
    p = (params if params is not None else InferenceParams()).replace(overrides)
    blocks = model.components() if isinstance(model, TemporalTaskModel) else (model,)
    parts = []
    for arrays in blocks:
        pre = remove_contradictions(arrays, p)
        threads = execution_threads(pre, p)
        fixed = fix_concurrency(pre, threads, p)
        subtasks = split_subtasks(pre, threads, fixed)
        parts.append(ComponentTrace(pre, threads, fixed, subtasks, order_subtasks(pre, subtasks, p)))
    position = {a: k for k, a in enumerate(model.actions)}
    structure = task_structure(parts, position)
    return structure, InferenceTrace(p, tuple(parts), structure)


def explain(source: InferenceTrace | TemporalTaskModel | ModelArrays, a: str, b: str, **params: float) -> str:
    """Why inference relates actions ``a`` and ``b`` as it does: their frequencies and each step's verdict.

    For debugging a model ("why is there no order between these two?"); the text is for people, its
    wording may change. It names the model's ``forbid`` rules that decided the pair.

    Args:
        source: the trace of a run (:func:`infer_with_trace`), or a model to run inference on.
        **params: overrides of :class:`InferenceParams`, only with a model.

    Raises:
        InputError: for an action the model does not have, or a bad parameter.
    """
    if isinstance(source, InferenceTrace):
        if params:
            raise InputError("explain: parameters belong to the inference run; the trace has its own")
        trace = source
    else:
        trace = infer_with_trace(source, **params)[1]
    return explanation(trace, a, b)
