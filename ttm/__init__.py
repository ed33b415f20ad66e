"""Temporal task models learned from bimanual demonstrations (the method of the paper, Sections III-IV).

Modules, in data-flow order: :mod:`ttm.allen` (soft Allen relations), :mod:`ttm.demonstration`
(segments and demonstrations, JSON and bimacs input), :mod:`ttm.model` (the weighted temporal task
model), :mod:`ttm.inference` (the five inference steps) and :mod:`ttm.structure` (their result).
"""
