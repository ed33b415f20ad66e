"""The thresholds of inference (:class:`InferenceParams`), each a named parameter with a documented default."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Mapping

from ttm.errors import InputError
from ttm.files import at, number


@dataclass(frozen=True)
class InferenceParams:
    """Thresholds of inference; the defaults reproduce the paper's outcomes (clean-up, Table V, Fig. 3/4).

    Attributes:
        support: the least share of the demonstrations' weight an action must appear in; rarer actions
            (mislabelled or incidental segments) are left out and reported in ``left_out``.
        precedence_share: a pair is "observed mostly as precedence" when before/meets/after/met_by make
            at least this share of its observations (step 1).
        contradiction: the minority direction's share of a precedence pair's observations from which the
            precedence is contradictory and removed (step 1). Design premise: a pair reversed in 20% or
            more of the demonstrations that show it is unordered, 5% or less is human error. 0.11 is the
            share above which k reversals in n are more likely under a 20% reversal rate than under a 5%
            error rate (binomial likelihood ratio: ln(0.95/0.8) / ln(0.2*0.95 / (0.05*0.8)) = 0.110).
            Table V's milk vs banana (27% reversed) is removed; one reversal in ten is kept.
        dominance: a relation is predominant when it holds in more than this share of the weight of the
            demonstrations that show both actions (threads, step 2; concurrency, step 3; before, step 5).
    """

    support: float = 0.1
    precedence_share: float = 0.5
    contradiction: float = 0.11
    dominance: float = 0.5

    def __post_init__(self) -> None:
        with at("inference parameters"):
            for f in fields(self):
                number(getattr(self, f.name), f.name, 0.0, 1.0)

    def replace(self, overrides: Mapping[str, float]) -> "InferenceParams":
        """These parameters with some fields overridden by name (``{"support": 0.2}``).

        Raises:
            InputError: for an unknown field or a value out of range.
        """
        names = [f.name for f in fields(self)]
        unknown = set(overrides) - set(names)
        if unknown:
            raise InputError(f"unknown inference parameter(s) {', '.join(sorted(unknown))} (valid: {', '.join(names)})")
        return InferenceParams(**{**{n: getattr(self, n) for n in names}, **overrides})
