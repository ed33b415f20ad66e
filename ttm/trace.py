"""What the five inference steps found: one frozen result per step, the trace of a run, and why a pair is
related as it is (:func:`explanation`).

The results are produced by the step functions of :mod:`ttm.inference` and hold indices into
:attr:`Precedences.actions` (sorted names); arrays are read-only.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from ttm.allen import RELATIONS, Relation
from ttm.errors import InputError
from ttm.structure import ActionPairs, FixedRelation, TaskStructure

if TYPE_CHECKING:
    from ttm.inference import InferenceParams

Pair = tuple[int, int]
M = Relation.MEETS.index


@dataclass(frozen=True, eq=False)
class Precedences:
    """Step 1: the model over the supported actions (in name order) and which precedences survive.

    Arrays are read-only and indexed like ``actions``; ``[i, j]`` reads "i to j".

    Attributes:
        actions: the actions inference uses, sorted by name (every tie is broken by this order).
        objects: the object of each action (None for a verb-only label).
        left_out: ``(action, reason)`` for the actions below the support threshold.
        forbidden: the model's :meth:`~ttm.model.TemporalTaskModel.forbid` rules ``(a, relation, b)``.
        frequencies: (n, n, 13) weighted relation frequencies.
        together: (n, n) weight of the demonstrations showing both actions.
        first_before: (n, n) number of demonstrations in which i first starts strictly before j.
        precedes: (n, n) weight of before + meets from i to j.
        precedence_share: (n, n) ``precedes`` over all observations of the pair.
        meets_share: (n, n) weight of ``meets`` over ``together`` (step 2 reads it).
        concurrent: (n, n) index of the predominant concurrent relation of each pair (step 3 fixes it).
        concurrent_share: (n, n) its weight over ``together``.
        mostly: (n, n) the pair is observed mostly as precedence and not predominantly concurrent.
        removed: (n, n, symmetric) its precedence is contradictory and removed.
    """

    actions: tuple[str, ...]
    objects: tuple[str | None, ...]
    left_out: tuple[tuple[str, str], ...]
    forbidden: frozenset[tuple[str, Relation, str]]
    frequencies: np.ndarray
    together: np.ndarray
    first_before: np.ndarray
    precedes: np.ndarray
    precedence_share: np.ndarray
    meets_share: np.ndarray
    concurrent: np.ndarray
    concurrent_share: np.ndarray
    mostly: np.ndarray
    removed: np.ndarray

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                value.flags.writeable = False

    def removed_pairs(self) -> ActionPairs:
        """The action pairs whose precedence was removed, each once (``a`` sorts before ``b``), as a view."""
        rows, cols = np.nonzero(np.triu(self.removed, 1))  # row by row: in the order of the names
        return ActionPairs(self.actions, rows, cols)


@dataclass(frozen=True)
class Network:
    """Relations fixed so far (steps 2 and 3), with the path-consistent network of each component.

    Attributes:
        fixed: ``(i, j) -> relation of i to j``, for i < j.
        component: the component id of each action (the actions joined by fixed relations).
        constraints: per component id, ``(u, v) -> bitmask`` of the relations still allowed from u to v,
            derived ones included.
    """

    fixed: Mapping[Pair, Relation]
    component: tuple[int, ...]
    constraints: Mapping[int, Mapping[Pair, int]]


@dataclass(frozen=True)
class Threads:
    """Step 2: execution threads, each a path of ``meets`` on one object.

    Attributes:
        successor: ``i -> j`` when i meets j within a thread.
        predecessor: the inverse of ``successor``.
        network: the fixed ``meets`` and their path-consistent networks.
    """

    successor: Mapping[int, int]
    predecessor: Mapping[int, int]
    network: Network

    def thread(self, head: int) -> tuple[int, ...]:
        """The thread that starts at ``head``."""
        chain = [head]
        while chain[-1] in self.successor:
            chain.append(self.successor[chain[-1]])
        return tuple(chain)


@dataclass(frozen=True)
class FixedRelations:
    """Step 3: the threads' ``meets`` plus the concurrency fixed between actions.

    Attributes:
        network: every fixed relation and the path-consistent networks.
        discarded: ``(i, relation, j)`` predominant relations not fixed because they contradicted
            relations fixed before them.
    """

    network: Network
    discarded: tuple[tuple[int, Relation, int], ...]


@dataclass(frozen=True)
class Subtasks:
    """Step 4: groups of actions, each with its threads (indices into :attr:`Precedences.actions`).

    Attributes:
        members: the actions of each subtask; an action shared by several subtasks is in each of them.
        threads: the threads of each subtask.
    """

    members: tuple[frozenset[int], ...]
    threads: tuple[tuple[tuple[int, ...], ...], ...]


@dataclass(frozen=True, eq=False)
class SubtaskOrder:
    """Step 5: the order between the subtasks of step 4 (indices into :attr:`Subtasks.members`).

    Attributes:
        before: (s, s) subtask a before subtask b, cycles (from inconsistent data) broken.
        reduced: its transitive reduction.
        score: (s,) how many more demonstrations (unweighted, per action) showed each subtask before the
            others than after them.
        sequence: the subtasks in the most often demonstrated order that respects ``before``.
    """

    before: np.ndarray
    reduced: np.ndarray
    score: np.ndarray
    sequence: tuple[int, ...]

    def __post_init__(self) -> None:
        for a in (self.before, self.reduced, self.score):
            a.flags.writeable = False


@dataclass(frozen=True)
class ComponentTrace:
    """The five steps' results over one group of actions shown together (:meth:`~ttm.model.TemporalTaskModel.components`)."""

    precedences: Precedences
    threads: Threads
    fixed: FixedRelations
    subtasks: Subtasks
    order: SubtaskOrder


@dataclass(frozen=True)
class InferenceTrace:
    """Every step's result of one inference run, per group of actions shown together, and the structure.

    No relation, order or subtask crosses two components, so each runs the five steps on its own.
    """

    params: InferenceParams
    components: tuple[ComponentTrace, ...]
    structure: TaskStructure

    def component_of(self, action: str) -> ComponentTrace | None:
        """The component whose step 1 kept ``action`` (None for an action left out or unknown)."""
        for c in self.components:
            if action in c.precedences.actions:
                return c
        return None

    @property
    def left_out(self) -> dict[str, str]:
        """Actions below the support threshold, with the reason."""
        return dict(self.structure.left_out)


@dataclass(frozen=True)
class StepsSummary:
    """What steps 1-3 did over all components, by action name (steps 4-5 are the structure): what the
    text and DOT views of the steps show (:func:`ttm.text.steps_text`, :func:`ttm.dot.steps_dot`)."""

    actions: tuple[str, ...]
    precedence_pairs: int
    removed: Sequence[tuple[str, str]]
    threads: tuple[tuple[str, ...], ...]
    meets: tuple[FixedRelation, ...]
    concurrency: tuple[FixedRelation, ...]
    discarded: tuple[FixedRelation, ...]

    @classmethod
    def of(cls, trace: InferenceTrace) -> "StepsSummary":
        actions, threads, meets, concurrency, discarded, pairs = [], [], [], [], [], 0
        for c in trace.components:
            name, chained = c.precedences.actions, c.threads.network.fixed
            actions += name
            pairs += int(np.triu(c.precedences.mostly | c.precedences.mostly.T, 1).sum())
            heads = [i for i in range(len(name)) if i not in c.threads.predecessor]
            threads += [tuple(name[i] for i in c.threads.thread(h)) for h in heads]
            for (i, j), r in c.fixed.network.fixed.items():
                (meets if (i, j) in chained else concurrency).append(FixedRelation(name[i], r, name[j]).basic())
            discarded += [FixedRelation(name[i], r, name[j]) for i, r, j in c.fixed.discarded]
        by_pair = lambda f: (f.source, f.target)  # noqa: E731
        return cls(tuple(sorted(actions)), pairs, trace.structure.removed_precedences, tuple(sorted(threads)),
                   tuple(sorted(meets, key=by_pair)), tuple(sorted(concurrency, key=by_pair)), tuple(discarded))


def explanation(trace: InferenceTrace, a: str, b: str) -> str:
    """The text of :func:`ttm.inference.explain`: the pair's observations and each step's verdict.

    Raises:
        InputError: for an action the model does not have.
    """
    structure, left_out = trace.structure, trace.left_out
    for name in (a, b):
        if name not in left_out and trace.component_of(name) is None:
            known = sorted([*(x for c in trace.components for x in c.precedences.actions), *left_out])
            raise InputError(f"unknown action {name!r} (the model has: {', '.join(known)})")
    forbidden_rules = trace.components[0].precedences.forbidden if trace.components else frozenset()
    rules = sorted(
        f"{x} {r.value} {y}" for x, r, y in forbidden_rules if (x, y) in ((a, b), (b, a))
    )
    forbidden = [f"  forbidden: {rule} (its frequency is frozen at 0 by a forbid rule)" for rule in rules]
    if a in left_out or b in left_out:
        return "\n".join([f"{x}: left out, {left_out[x]}" for x in (a, b) if x in left_out] + forbidden) + "\n"
    part = trace.component_of(a)
    if part is not trace.component_of(b):
        return "\n".join([f"{a} -> {b}: never shown together", *forbidden, _step_5(structure, a, b)]) + "\n"
    p, pre, fixed_relations = trace.params, part.precedences, part.fixed
    i, j = pre.actions.index(a), pre.actions.index(b)
    f, w, prec = pre.frequencies[i, j], pre.together[i, j], pre.precedes
    lines = [f"{a} -> {b}: shown together in demonstrations of weight {w:g}"]
    seen = ", ".join(f"{RELATIONS[r].value} {f[r]:g}" for r in np.argsort(-f, kind="stable") if f[r] > 0)
    lines.append(f"  observed: {seen or 'never'}")
    lines += forbidden
    both = prec[i, j] + prec[j, i]
    if both:
        counts = f"before/meets {prec[i, j]:g} vs after/met_by {prec[j, i]:g}"
        if pre.mostly[i, j]:
            minority = min(prec[i, j], prec[j, i]) / both
            verdict = "removed as contradictory" if pre.removed[i, j] else "kept"
            lines.append(f"  step 1: {counts}; minority {minority:.0%} (threshold {p.contradiction:.0%}): {verdict}")
        else:
            lines.append(f"  step 1: {counts}; not mostly precedence (or predominantly concurrent): no contradiction")
    fixed = fixed_relations.network.fixed.get((min(i, j), max(i, j)))
    if fixed is not None:
        r = fixed if i < j else fixed.inverse
        lines.append(f"  step {2 if r is Relation.MEETS else 3}: fixed {a} {r.value} {b}")
    else:
        share, best = pre.concurrent_share[i, j], RELATIONS[pre.concurrent[i, j]]
        concurrent = f"{best.value} in {share:.0%}" if share > 0 else "no concurrent relation"
        lines.append(f"  steps 2-3: meets in {pre.meets_share[i, j]:.0%}, {concurrent} of the demonstrations showing "
                     f"both (fixed above {p.dominance:.0%}): nothing fixed")
        rejected = [r for x, r, y in fixed_relations.discarded if (x, y) == (i, j)]
        rejected += [r.inverse for x, r, y in fixed_relations.discarded if (x, y) == (j, i)]
        if rejected:
            lines.append(f"  step 3: {a} {rejected[0].value} {b} was predominant but contradicted relations fixed before")
    lines.append(_step_5(structure, a, b))
    return "\n".join(lines) + "\n"


def _step_5(structure: TaskStructure, a: str, b: str) -> str:
    """The line on the subtasks of ``a`` and ``b``: the one they share (step 4), or their order (step 5)."""
    sa, sb = structure.subtask_of(a), structure.subtask_of(b)
    where = lambda ss: "/".join(f"{t.id} {t.name}" for t in ss)  # noqa: E731
    common = [t for t in sa if t in sb]
    if common:
        return f"  step 4: both in subtask {where(common)}"
    closure = structure.precedence_graph(closure=True)
    order = [(x.id, y.id) for x in sa for y in sb if closure.has_edge(x.id, y.id)]
    order += [(y.id, x.id) for x in sa for y in sb if closure.has_edge(y.id, x.id)]
    relation = " and ".join(f"{x} before {y}" for x, y in order) or "no order between them"
    return f"  step 5: subtasks {where(sa)} and {where(sb)}: {relation}"
