"""Temporal task models learned from bimanual demonstrations (the method of the paper, Sections III-V).

Modules, in data-flow order: :mod:`ttm.action` (:class:`Action`: verb and object), :mod:`ttm.allen` (soft
Allen relations), :mod:`ttm.demonstration` (segments and demonstrations, JSON and KIT bimacs input),
:mod:`ttm.model` (the weighted temporal task
model, stored in :mod:`ttm.counts` keyed by :mod:`ttm.pairs`, its file format in :mod:`ttm.model_file`),
:mod:`ttm.inference` (a package: the five inference steps as functions, one module each, with
:mod:`ttm.consistency` for Allen path consistency), :mod:`ttm.trace` (each step's result and
``explain``) and :mod:`ttm.structure` (the result), :mod:`ttm.text` and :mod:`ttm.dot` (text and
DOT views of structures and steps).
Evaluation: :mod:`ttm.synthetic` (demonstrations generated from a task spec) and :mod:`ttm.evaluation`
(precision/recall over learning scenarios, baselines, noise). :mod:`ttm.errors` holds the input-error
type; :mod:`ttm.files` is the one reading layer every reader uses (limits, checked fields) and the output
rules (atomic writes, refused targets).
"""

from ttm.action import Action

__all__ = ["Action"]
