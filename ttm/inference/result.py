"""The :class:`~ttm.structure.TaskStructure` from the five steps' results: subtasks numbered, named, related."""

from __future__ import annotations

from collections import Counter
from typing import Mapping

import numpy as np

from ttm.action import Action, main_object
from ttm.allen import Relation
from ttm.inference.order import demonstrated_order
from ttm.structure import FixedRelation, Subtask, TaskStructure, subtask_kind
from ttm.trace import ComponentTrace, Pair, Precedences


def task_structure(parts: list[ComponentTrace], position: Mapping[str, int]) -> TaskStructure:
    """The task structure of all components: subtasks numbered in the most often demonstrated order."""
    left_out = tuple(sorted((x for c in parts for x in c.precedences.left_out), key=lambda x: position[x[0]]))
    if not any(c.precedences.actions for c in parts):
        return TaskStructure(subtasks=(), left_out=left_out)
    if len(parts) == 1:  # step 5 has sequenced them already
        numbering, sequence = [(0, k) for k in range(len(parts[0].subtasks.members))], parts[0].order.sequence
    else:
        ranks = []
        for c in parts:
            label, first = c.fixed.network.component, {}
            for i, k in enumerate(label):
                first.setdefault(k, c.precedences.actions[i])  # actions are sorted: the first is the least
            ranks.append([first[label[min(m)]] for m in c.subtasks.members])
        numbering, sequence = demonstrated_order(
            [(c.precedences, c.subtasks.members, c.order.before, c.order.score, rank) for c, rank in zip(parts, ranks)]
        )
    ids = {numbering[x]: f"S{pos + 1}" for pos, x in enumerate(sequence)}
    counts = [Counter(i for m in c.subtasks.members for i in m) for c in parts]
    names = _unique_names([_name(parts[c].precedences, parts[c].subtasks.members[k], counts[c])
                           for c, k in (numbering[x] for x in sequence)])
    relations = [_relations_by_component(c) for c in parts]
    subtasks = [_subtask(parts[c], k, ids[c, k], name, relations[c])
                for (c, k), name in zip((numbering[x] for x in sequence), names)]
    precedence = tuple(sorted(
        (ids[c, a], ids[c, b]) for c, part in enumerate(parts) for a, b in zip(*np.nonzero(part.order.reduced))
    ))
    removed = tuple(sorted(pair for c in parts for pair in c.precedences.removed_pairs())) if len(parts) > 1 else (
        parts[0].precedences.removed_pairs())  # one part's pairs are sorted already
    return TaskStructure(tuple(subtasks), precedence, left_out, removed)


def _relations_by_component(part: ComponentTrace) -> dict[int, list[tuple[Pair, Relation]]]:
    """The fixed relations of each component of fixed relations (a subtask's lie in one)."""
    out: dict[int, list[tuple[Pair, Relation]]] = {}
    for (i, j), r in part.fixed.network.fixed.items():
        out.setdefault(part.fixed.network.component[i], []).append(((i, j), r))
    return out


def _subtask(part: ComponentTrace, k: int, sid: str, name: str, relations: dict[int, list]) -> Subtask:
    pre, m = part.precedences, part.subtasks.members[k]
    names = pre.actions
    rels = sorted(
        (FixedRelation.stated_basic(names[i], r, names[j])
         for (i, j), r in relations.get(part.fixed.network.component[min(m)], ()) if i in m and j in m),
        key=lambda f: (f.source, f.target),
    )
    named = sorted((tuple(pre.actions[i] for i in t) for t in part.subtasks.threads[k]), key=lambda t: (-len(t), t))
    return Subtask(sid, name, tuple(sorted(pre.actions[i] for i in m)), tuple(named), subtask_kind(len(named)), tuple(rels))


def _name(pre: Precedences, m: frozenset[int], counts: Counter[int]) -> str:
    """The object most of the subtask's own actions handle (those no other subtask shares), else the first verb."""
    own = [Action.parse(pre.actions[i]) for i in m if counts[i] == 1] or [Action.parse(pre.actions[i]) for i in m]
    return main_object(own) or min(a.verb for a in own)


def _unique_names(names: list[str]) -> list[str]:
    seen: Counter[str] = Counter()
    out = []
    for n in names:
        seen[n] += 1
        out.append(n if seen[n] == 1 else f"{n}_{seen[n]}")
    return out
