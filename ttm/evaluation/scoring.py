"""Constraints of a structure and their precision and recall against a ground truth."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from ttm.allen import Relation
from ttm.structure import TaskStructure


Constraint = tuple[str, Relation, str]


def constraint(a: str, relation: Relation, b: str) -> Constraint:
    """The normalised constraint ``a relation b``: the smaller name first."""
    return (a, relation, b) if a <= b else (b, relation.inverse, a)


def constraints(structure: TaskStructure) -> frozenset[Constraint]:
    """Fixed intra-subtask relations plus ``before`` between the unshared actions of ordered subtasks."""
    out = {constraint(r.source, r.relation, r.target) for s in structure.subtasks for r in s.relations}
    count = Counter(a for s in structure.subtasks for a in s.actions)
    by_id = {s.id: s for s in structure.subtasks}
    for x, y in structure.precedence_graph(closure=True).edges:
        for a in by_id[x].actions:
            for b in by_id[y].actions:
                if count[a] == 1 and count[b] == 1:
                    out.add(constraint(a, Relation.BEFORE, b))
    return frozenset(out)


@dataclass(frozen=True)
class Score:
    """Precision and recall of one set of constraints, and whether its inter-subtask part is exact."""

    precision: float
    recall: float
    correct: bool


@dataclass(frozen=True)
class Truth:
    """Ground truth prepared for scoring: its constraints, and which action pairs share a subtask."""

    constraints: frozenset[Constraint]
    same_subtask: frozenset[tuple[str, str]]

    @classmethod
    def of(cls, structure: TaskStructure) -> "Truth":
        pairs = {tuple(sorted((a, b))) for s in structure.subtasks for a in s.actions for b in s.actions if a != b}
        return cls(constraints(structure), frozenset(pairs))

    def inter(self, cs: frozenset[Constraint]) -> frozenset[Constraint]:
        """The constraints between actions that share no ground-truth subtask."""
        return frozenset(c for c in cs if (c[0], c[2]) not in self.same_subtask)


def score(inferred: frozenset[Constraint], truth: Truth) -> Score:
    """TP, FP, FN exactly as the module describes; precision 0 for an empty inference, recall 1 for a ground
    truth without constraints."""
    tp = len(inferred & truth.constraints)
    precision = tp / len(inferred) if inferred else 0.0
    recall = tp / len(truth.constraints) if truth.constraints else 1.0
    return Score(precision, recall, truth.inter(inferred) == truth.inter(truth.constraints))
